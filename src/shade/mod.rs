//! Shading models, as Cycles evaluates them, for the renderer's face and
//! edge passes (work in progress: the GGX lobe and its multiscatter
//! compensation so far).

pub mod ggx;
