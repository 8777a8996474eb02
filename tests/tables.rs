//! The shading tables are built lazily, inside a lock that every other
//! thread asking for them waits on. This file is its own process, so the
//! tables start unbuilt here; its one test is the case that once hung two
//! renders begun together: a plain thread starts building a table while
//! every worker of rayon's pool asks for it too.

use std::sync::{mpsc, Arc, Barrier};
use std::time::Duration;

/// Start building a table from this (non-pool) thread while every pool
/// worker, a moment later, asks for the same table. With the rows handed
/// to the pool the build waited on workers that waited on the build.
fn build_while_the_pool_waits(name: &str, table: fn() -> f64) {
    let workers = rayon::current_num_threads();
    let (done, finished) = mpsc::channel();
    let gate = Arc::new(Barrier::new(workers + 1));
    std::thread::spawn({
        let gate = gate.clone();
        let done = done.clone();
        move || {
            // Every worker waits at the gate, then gives this thread a head
            // start into the build before asking for the table itself.
            rayon::broadcast(|_| {
                gate.wait();
                std::thread::sleep(Duration::from_millis(50));
                table()
            });
            let _ = done.send("pool");
        }
    });
    std::thread::spawn(move || {
        gate.wait();
        table();
        let _ = done.send("builder");
    });
    // The albedo table takes about 0.2 s of work on one core; a minute is
    // far beyond any machine's build and ends the test instead of hanging.
    for _ in 0..2 {
        if let Err(e) = finished.recv_timeout(Duration::from_secs(60)) {
            panic!("{name}: the table build and the pool waited on each other ({e})");
        }
    }
}

#[test]
fn tables_build_while_every_pool_worker_waits_for_them() {
    build_while_the_pool_waits("GGX albedo", || {
        edgeflux::shade::ggx::albedo_table()[16][16]
    });
    // A Fresnel-factor slice that nothing here has built yet (F0 = 0.3).
    build_while_the_pool_waits("Fresnel factor", || {
        edgeflux::shade::principled::fresnel_factor(0.5, 0.25, 3.4)
    });
}
