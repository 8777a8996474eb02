//! The edge pass: fillet highlights as a luminous wireframe. The φ-integral
//! of a fillet's response (`response`, with the paper's cos^k lobe in
//! closed form in `blinn` and the reference lobe integral in `integral`),
//! with the BSDF's cosines at each fillet point (`cosines`), drawn per
//! slice and pixel (`splat`), the rolling-ball corner patches
//! (`corner`), shadows of the bevelled solid (`cutaway`) and where they
//! cross a fillet (`lit`), and the
//! brute-force surface integral the tests hold them to (`brute`).

pub mod band;
pub mod blinn;
pub mod brute;
pub mod corner;
pub mod cosines;
pub mod cutaway;
pub mod integral;
pub mod lit;
pub mod response;
pub mod splat;
pub mod trig;
