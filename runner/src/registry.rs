//! Stage kinds by name: the built-in `command` and whatever the binary registers.

use mefi_stage::DynStage;
use std::collections::BTreeMap;
use std::sync::Arc;

/// The stage kinds a binary knows.
#[derive(Clone, Default)]
pub struct Registry {
    kinds: BTreeMap<String, Arc<dyn DynStage>>,
}

impl Registry {
    /// A registry with the built-in kinds (`command`).
    pub fn with_builtins() -> Self {
        let mut r = Registry::default();
        r.register(crate::command::CommandStage);
        r
    }

    /// Registers a stage kind under its name; a second kind of the same name replaces the first.
    pub fn register(&mut self, stage: impl DynStage + 'static) {
        self.kinds.insert(stage.kind().to_string(), Arc::new(stage));
    }

    pub fn get(&self, kind: &str) -> Option<&Arc<dyn DynStage>> {
        self.kinds.get(kind)
    }

    pub fn kinds(&self) -> impl Iterator<Item = &str> {
        self.kinds.keys().map(String::as_str)
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, &Arc<dyn DynStage>)> {
        self.kinds.iter().map(|(k, v)| (k.as_str(), v))
    }
}
