//! The edge pass: fillet highlights as a luminous wireframe (work in
//! progress: the φ-integral of a fillet's specular lobe so far).

pub mod integral;
