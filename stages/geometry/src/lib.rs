//! The geometry stage: the LV from elliptical sections or clinical measurements, its outflow
//! tract, the aortic root with three leaflets, and their meshes at refinement levels.
//!
//! Frame and units: mm; z is the LV long axis (apex below, base plane z = 0), x runs from the
//! septum (−x) to the posterior wall (+x), y from inferior (−y) to anterior (+y). The root has its
//! own frame: axis +z from the annulus plane z = 0.

pub mod leaflets;
pub mod lv;
pub mod params;
pub mod root;
pub mod stage;

pub use params::GeometryParams;
pub use stage::GeometryStage;
