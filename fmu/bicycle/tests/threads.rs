#![forbid(unsafe_code)]
//! 8 threads, each with its own BicycleLPV instance, compute bit for bit what
//! the same 8 runs compute one after another (the safe `fmi2::Instance` API;
//! the C-ABI version of this test is `tests/conformance/test_concurrency.py`).
//!
//! The threaded runs go first, so the 8 threads also race on the first use of
//! the process-wide model description.

use bicycle::model::vr;
use bicycle::Bicycle;
use fmi2::{Fmi2Status, Instance};

const THREADS: usize = 8;
const STEPS: usize = 500;
const H: f64 = 0.002;

/// Every Real after every step of worker `w`, as bits. The speed changes at
/// every step, so each step computes a new discretization.
fn run(w: usize) -> Vec<u64> {
    let name = format!("worker-{w}");
    let bike = Instance::<Bicycle>::standalone(&name);
    let Some(mut bike) = bike else {
        panic!("instantiating {name} failed");
    };
    let phi0 = 0.01 * (w as f64 + 1.0);
    assert_eq!(
        bike.set_real(&[vr::PHI_0.number()], &[phi0]),
        Fmi2Status::Ok
    );
    assert_eq!(bike.enter_initialization_mode(), Fmi2Status::Ok);
    assert_eq!(bike.exit_initialization_mode(), Fmi2Status::Ok);
    let all: Vec<u32> = (0..=vr::DELTA_DOT.number()).collect();
    let mut out = vec![0.0; all.len()];
    let mut bits = Vec::with_capacity(STEPS * all.len());
    for k in 0..STEPS {
        let phase = 0.37 * k as f64 + 1.3 * w as f64;
        let inputs = [
            0.05 * phase.sin(),
            0.02 * phase.cos(),
            3.0 + 0.5 * phase.sin(),
        ];
        let refs = [vr::T_DELTA, vr::T_PHI, vr::V].map(|r| r.number());
        assert_eq!(bike.set_real(&refs, &inputs), Fmi2Status::Ok);
        assert_eq!(bike.do_step(k as f64 * H, H), Fmi2Status::Ok);
        assert_eq!(bike.get_real(&all, &mut out), Fmi2Status::Ok);
        bits.extend(out.iter().map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn eight_threads_equal_eight_sequential_runs_bit_for_bit() {
    let barrier = std::sync::Barrier::new(THREADS);
    let threaded: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..THREADS)
            .map(|w| {
                let barrier = &barrier;
                s.spawn(move || {
                    barrier.wait();
                    run(w)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("worker panicked"))
            .collect()
    });
    let sequential: Vec<Vec<u64>> = (0..THREADS).map(run).collect();
    for w in 0..THREADS {
        assert!(
            threaded[w] == sequential[w],
            "worker {w} differs when run in parallel"
        );
    }
    // Different workers, different trajectories: a swapped instance cannot pass.
    for w in 1..THREADS {
        assert_ne!(sequential[w], sequential[0]);
    }
}
