#![forbid(unsafe_code)]
//! Native cost of one Model Exchange derivative evaluation of BicycleWhipple, at a leaning,
//! steering state riding at 2.1 m/s: the equations alone (`Bicycle::motion`), the model's
//! `derivatives` as the FMI layer calls it, and the layer's `fmi2SetContinuousStates` +
//! `fmi2GetDerivatives` without the C ABI's thin shell. Every iteration moves the state by
//! a few ulps-of-the-angle steps, as an integrator does, so that nothing can be answered from
//! the previous call. Run: `cargo bench -p whipple --bench derivatives`.

use criterion::{criterion_group, criterion_main, Criterion};
use fmi2::abi::Fmi2EventInfo;
use fmi2::model::Model;
use fmi2::values::Table;
use fmi2::{Fmi2Status, Instance, Values};
use std::hint::black_box;
use whipple::model::vr;
use whipple::BicycleWhipple;
use whipple_equations::{Bicycle, State, Torques};

/// The ODE state `[x, y, psi, phi, delta, theta_R, theta_F, phi_dot, delta_dot, theta_R_dot]`:
/// 0.1 rad of roll, 0.05 rad of steer, rear wheel at −7 rad/s (2.1 m/s).
const X: [f64; 10] = [0.0, 0.0, 0.0, 0.1, 0.05, 0.0, 0.0, 0.2, -0.1, -7.0];

/// `X` moved along by step `i` (1024 distinct states, 1e-9 rad apart in roll and steer).
fn moved(i: u32) -> [f64; 10] {
    let mut x = X;
    let s = 1e-9 * f64::from(i & 1023);
    x[3] += s;
    x[4] -= s;
    x[7] += s;
    x
}

fn bench(c: &mut Criterion) {
    let Ok(bicycle) = Bicycle::new(&lpv::bicycle::Whipple::benchmark()) else {
        panic!("the benchmark is a bicycle")
    };
    let mut i = 0_u32;
    c.bench_function("Bicycle::motion", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let x = moved(i);
            let state = State {
                psi: x[2],
                phi: x[3],
                delta: x[4],
                phi_dot: x[7],
                delta_dot: x[8],
                theta_r_dot: x[9],
            };
            black_box(bicycle.motion(black_box(&state), &Torques::default()))
        })
    });

    let description = whipple::description();
    let Ok(table) = Table::new(&description) else {
        panic!("the description's table")
    };
    let mut values = Values::start(&description, &table);
    let mut model = BicycleWhipple::new(&values);
    c.bench_function("BicycleWhipple::derivatives", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            values.set_group(vr::STATE, moved(i));
            black_box(model.derivatives(&mut values, 0.0)).ok();
            black_box(values.group(vr::DERIVATIVES))
        })
    });

    let Some(mut instance) = Instance::<BicycleWhipple>::standalone_model_exchange("bench") else {
        panic!("a Model Exchange instance")
    };
    let mut info = Fmi2EventInfo::default();
    assert_eq!(instance.setup_experiment(0.0, None), Fmi2Status::Ok);
    assert_eq!(instance.enter_initialization_mode(), Fmi2Status::Ok);
    assert_eq!(instance.exit_initialization_mode(), Fmi2Status::Ok);
    assert_eq!(
        instance.new_discrete_states(Some(&mut info)),
        Fmi2Status::Ok
    );
    assert_eq!(instance.enter_continuous_time_mode(), Fmi2Status::Ok);
    let mut dx = [0.0; 10];
    c.bench_function("set_continuous_states + get_derivatives", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let x = moved(i);
            black_box(instance.set_continuous_states(black_box(&x)));
            black_box(instance.get_derivatives(&mut dx));
            black_box(dx)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
