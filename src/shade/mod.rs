//! Shading models, as Cycles evaluates them, for the renderer's face and
//! edge passes: the GGX lobe and its multiscatter compensation, the
//! Fresnel terms and the Principled BSDF assembled from them.

pub mod fresnel;
pub mod ggx;
pub mod principled;

/// Fill every row of a table, `fill(index, row)`, on threads of its own,
/// as many as rayon's pool has (so `--threads` holds), each taking the next
/// row left.
///
/// Not on rayon's pool: the tables are built inside a `OnceLock`
/// initialiser, which blocks every other thread that asks for the table
/// meanwhile. Rows handed to the pool wait for its workers, and those
/// workers may be the very threads blocked on the lock: two renders begun
/// together from two threads of a 2-core machine waited forever that way.
pub(crate) fn fill_rows<T: Send>(rows: &mut [T], fill: impl Fn(usize, &mut T) + Sync) {
    let threads = rayon::current_num_threads().clamp(1, rows.len().max(1));
    let next = std::sync::Mutex::new(rows.iter_mut().enumerate());
    let work = || loop {
        // A poisoned lock means another filler panicked: stop, and let
        // the scope pass its panic on.
        let Some((index, row)) = next.lock().ok().and_then(|mut rows| rows.next()) else {
            return;
        };
        fill(index, row);
    };
    std::thread::scope(|scope| {
        for _ in 1..threads {
            scope.spawn(work);
        }
        work();
    });
}
