#![forbid(unsafe_code)]
//! Native cost of one BicycleLPV `fmi2DoStep` through the FMI layer (state and
//! time checks included), with the discretization cached and with a new `v`
//! every step. Run: `cargo bench -p bicycle --bench do_step`.

use bicycle::model::vr;
use bicycle::Bicycle;
use criterion::{criterion_group, criterion_main, Criterion};
use fmi2::{Fmi2Status, Instance};
use std::hint::black_box;

fn initialized() -> Box<Instance<Bicycle>> {
    let Some(mut inst) = Instance::<Bicycle>::standalone("bench") else {
        panic!("instantiate failed")
    };
    assert_eq!(
        inst.set_real(&[vr::PHI_0.number()], &[0.01]),
        Fmi2Status::Ok
    );
    assert_eq!(inst.enter_initialization_mode(), Fmi2Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Fmi2Status::Ok);
    // A speed in the self-stable window keeps the state bounded over millions of
    // steps, and a constant roll torque keeps it away from zero: a state decaying
    // into subnormal numbers would time the FPU's slow path, not the step.
    assert_eq!(inst.set_real(&[vr::V.number()], &[3.5]), Fmi2Status::Ok);
    assert_eq!(inst.set_real(&[vr::T_PHI.number()], &[0.5]), Fmi2Status::Ok);
    inst
}

fn bench(c: &mut Criterion) {
    let h = 0.01;
    let mut inst = initialized();
    c.bench_function("bicycle do_step (cached discretization)", |b| {
        b.iter(|| {
            let t = inst.time();
            black_box(inst.do_step(black_box(t), black_box(h)))
        })
    });

    let mut inst = initialized();
    let mut k = 0u32;
    c.bench_function("bicycle set v + do_step (new v every step)", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            // Distinct speeds in the self-stable window keep the state bounded.
            let v = 3.4 + f64::from(k % 1000) * 1e-4;
            let t = inst.time();
            inst.set_real(&[vr::V.number()], &[v]);
            black_box(inst.do_step(black_box(t), black_box(h)))
        })
    });

    let mut inst = initialized();
    c.bench_function("bicycle set v (unchanged) + do_step", |b| {
        b.iter(|| {
            let t = inst.time();
            inst.set_real(&[vr::V.number()], &[3.5]);
            black_box(inst.do_step(black_box(t), black_box(h)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
