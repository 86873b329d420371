//! `mefi-testbed`: the `mefi` runner with test stages that do real file work, for the runner's
//! integration tests (`testbed/tests/`). Not part of the study.
//!
//! Every stage appends its instance name to the file named by `MEFI_TESTBED_EXEC_LOG` (if set)
//! when it runs, so that tests can count executions across processes; `MEFI_TESTBED_FAIL=NAME:HOW`
//! makes instance NAME fail (`panic`, `error`, `nan`); `MEFI_TESTBED_IMPL_SALT` changes the
//! implementation digest, as a source edit would.

use mefi_stage::{Context, Params, Resources, Stage, StageError, Summary, Validator};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write;

fn note_execution(ctx: &Context<'_>) -> Result<(), StageError> {
    if let Ok(path) = std::env::var("MEFI_TESTBED_EXEC_LOG") {
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| StageError::io(&path, e))?;
        f.write_all(format!("{}\n", ctx.instance).as_bytes())
            .map_err(|e| StageError::io(&path, e))?;
    }
    match std::env::var("MEFI_TESTBED_FAIL") {
        Ok(spec) => match spec.split_once(':') {
            Some((name, "panic")) if name == ctx.instance => {
                panic!("testbed: asked to panic in {name}")
            }
            Some((name, "error")) if name == ctx.instance => Err(StageError::Diverged {
                at: "time step 3 (t = 0.003 s)".into(),
                residual: 1.5e3,
                detail: "testbed: asked to fail".into(),
            }),
            _ => Ok(()),
        },
        Err(_) => Ok(()),
    }
}

fn salted(digest: &'static str) -> String {
    match std::env::var("MEFI_TESTBED_IMPL_SALT") {
        Ok(salt) => blake3::hash(format!("{digest}{salt}").as_bytes())
            .to_hex()
            .to_string(),
        Err(_) => digest.to_string(),
    }
}

/// `text`: writes `text` `copies` times (one per line) after the concatenated `out.txt` of its
/// inputs, and a sum computed in parallel over `n` terms (deterministic: fixed-order reduction).
struct Text;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextParams {
    text: String,
    #[serde(default = "one")]
    copies: u32,
    #[serde(default = "unit")]
    scale: f64,
    #[serde(default)]
    options: TextOptions,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TextOptions {
    #[serde(default)]
    upper: bool,
    #[serde(default)]
    n: u32,
}

fn one() -> u32 {
    1
}
fn unit() -> f64 {
    1.0
}

impl Params for TextParams {
    fn validate(&self, v: &mut Validator) {
        v.range("copies", self.copies, 1, 100, "");
        v.range("scale", self.scale, 0.0, 10.0, "");
        v.range("options.n", self.options.n, 0, 1_000_000, "terms");
    }
}

impl Stage for Text {
    type Params = TextParams;
    fn kind(&self) -> &'static str {
        "text"
    }
    fn description(&self) -> &'static str {
        "writes text after its inputs' text"
    }
    fn implementation_digest(&self) -> &'static str {
        mefi_stage::implementation_digest!()
    }
    fn implementation_digest_for(
        &self,
        _: &TextParams,
        _: &std::path::Path,
    ) -> Result<String, String> {
        Ok(salted(mefi_stage::implementation_digest!()))
    }
    fn run(&self, p: &TextParams, ctx: &mut Context<'_>) -> Result<Summary, StageError> {
        note_execution(ctx)?;
        let mut body = String::new();
        for arts in ctx.inputs.slots.values() {
            for a in arts {
                let path = a.file("out.txt");
                body.push_str(
                    &std::fs::read_to_string(&path).map_err(|e| StageError::io(&path, e))?,
                );
            }
        }
        for _ in 0..p.copies {
            let line = if p.options.upper {
                p.text.to_uppercase()
            } else {
                p.text.clone()
            };
            body.push_str(&line);
            body.push('\n');
        }
        // A parallel sum whose chunks are reduced in a fixed order, so that the bytes do not depend
        // on the thread count.
        let partial: Vec<f64> = (0..p.options.n as usize)
            .collect::<Vec<_>>()
            .par_chunks(1000)
            .map(|c| c.iter().map(|&k| p.scale / (1.0 + k as f64)).sum::<f64>())
            .collect();
        let sum: f64 = partial.iter().sum();
        std::fs::create_dir_all(ctx.out("sub")).map_err(|e| StageError::io(ctx.out("sub"), e))?;
        std::fs::write(ctx.out("out.txt"), &body)
            .map_err(|e| StageError::io(ctx.out("out.txt"), e))?;
        std::fs::write(ctx.out("sub/sum.txt"), format!("{sum:.17e}\n"))
            .map_err(|e| StageError::io(ctx.out("sub/sum.txt"), e))?;
        ctx.log(format!("wrote {} bytes", body.len()));
        let nan =
            std::env::var("MEFI_TESTBED_FAIL").is_ok_and(|s| s == format!("{}:nan", ctx.instance));
        Ok(Summary::new()
            .with("lines", body.lines().count())
            .with("sum", if nan { f64::NAN } else { sum }))
    }
}

/// `count`: writes only the number of lines of its inputs' `out.txt`, so that an upstream change
/// that keeps the line count gives byte-identical output (early cutoff).
struct Count;

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoParams {}

impl Params for NoParams {}

impl Stage for Count {
    type Params = NoParams;
    fn kind(&self) -> &'static str {
        "count"
    }
    fn description(&self) -> &'static str {
        "counts its inputs' lines"
    }
    fn implementation_digest(&self) -> &'static str {
        mefi_stage::implementation_digest!()
    }
    fn run(&self, _: &NoParams, ctx: &mut Context<'_>) -> Result<Summary, StageError> {
        note_execution(ctx)?;
        let mut lines = 0;
        for a in ctx.inputs.slots.values().flatten() {
            let path = a.file("out.txt");
            lines += std::fs::read_to_string(&path)
                .map_err(|e| StageError::io(&path, e))?
                .lines()
                .count();
        }
        std::fs::write(ctx.out("out.txt"), format!("{lines}\n"))
            .map_err(|e| StageError::io(ctx.out("out.txt"), e))?;
        Ok(Summary::new().with("lines", lines))
    }
}

/// `slow`: writes `chunks` chunks of 64 KiB into `big.bin`, sleeping `chunk_ms` between them, so
/// that a test can kill the process mid-write.
struct Slow;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SlowParams {
    chunks: u32,
    chunk_ms: u64,
}

impl Params for SlowParams {
    fn validate(&self, v: &mut Validator) {
        v.range("chunks", self.chunks, 1, 10_000, "");
        v.range("chunk_ms", self.chunk_ms, 0, 10_000, "ms");
    }
}

impl Stage for Slow {
    type Params = SlowParams;
    fn kind(&self) -> &'static str {
        "slow"
    }
    fn description(&self) -> &'static str {
        "writes a file slowly"
    }
    /// A job of its own on Slurm (the tests kill a head while it runs).
    fn resources(&self) -> Resources {
        Resources::own_job(1, 256, 5)
    }
    fn implementation_digest(&self) -> &'static str {
        mefi_stage::implementation_digest!()
    }
    fn run(&self, p: &SlowParams, ctx: &mut Context<'_>) -> Result<Summary, StageError> {
        note_execution(ctx)?;
        let path = ctx.out("big.bin");
        let mut f = std::fs::File::create(&path).map_err(|e| StageError::io(&path, e))?;
        let chunk = vec![7u8; 64 * 1024];
        for i in 0..p.chunks {
            ctx.check_cancelled()?;
            f.write_all(&chunk).map_err(|e| StageError::io(&path, e))?;
            f.flush().map_err(|e| StageError::io(&path, e))?;
            ctx.log(format!("chunk {i}"));
            std::thread::sleep(std::time::Duration::from_millis(p.chunk_ms));
        }
        Ok(Summary::new().with("bytes", (p.chunks as usize) * chunk.len()))
    }
}

fn main() -> std::process::ExitCode {
    let mut registry = mefi_runner::Registry::with_builtins();
    registry.register(Text);
    registry.register(Count);
    registry.register(Slow);
    mefi_runner::cli::main(registry)
}
