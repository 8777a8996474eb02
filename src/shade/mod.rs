//! Shading models, as Cycles evaluates them, for the renderer's face and
//! edge passes (work in progress: the GGX lobe and its multiscatter
//! compensation, and the Fresnel terms, so far).

pub mod fresnel;
pub mod ggx;
