//! The edge pass: fillet highlights as a luminous wireframe (work in
//! progress: the φ-integral of a fillet's specular lobe, for GGX by
//! quadrature and for the paper's cos^k lobe in closed form, so far).

pub mod blinn;
pub mod brute;
pub mod corner;
pub mod integral;
pub mod response;
pub mod splat;
