//! Shading models, as Cycles evaluates them, for the renderer's face and
//! edge passes (work in progress: the GGX lobe and its multiscatter
//! compensation, the Fresnel terms and the Principled BSDF assembled from
//! them).

pub mod fresnel;
pub mod ggx;
pub mod principled;
