//! Writes two illustrative descriptions (a plant and a sampled controller) to a
//! directory, to show the API and to feed the files to an XSD validator:
//!
//! `cargo run -p model-description --example write_descriptions -- <dir>`
//!
//! The variable tables here are examples only; the FMUs declare their own.

use std::error::Error;
use std::path::PathBuf;

use model_description::{
    BaseUnit, Causality, CoSimulation, DefaultExperiment, DependencyKind, DisplayUnit, Initial,
    LogCategory, ModelDescription, ScalarVariable, Unit, Variability,
};

fn unit(name: &str, base_unit: BaseUnit, display_units: Vec<DisplayUnit>) -> Unit {
    Unit {
        name: name.to_owned(),
        base_unit,
        display_units,
    }
}

fn units() -> Vec<Unit> {
    let si = BaseUnit {
        factor: 1.0,
        ..BaseUnit::default()
    };
    let deg = |name: &str| DisplayUnit {
        name: name.to_owned(),
        factor: 180.0 / std::f64::consts::PI,
        offset: 0.0,
    };
    vec![
        unit(
            "rad",
            BaseUnit {
                rad: 1,
                ..si.clone()
            },
            vec![deg("deg")],
        ),
        unit(
            "rad/s",
            BaseUnit {
                rad: 1,
                s: -1,
                ..si.clone()
            },
            vec![deg("deg/s")],
        ),
        unit(
            "m/s",
            BaseUnit {
                m: 1,
                s: -1,
                ..si.clone()
            },
            vec![DisplayUnit {
                name: "km/h".to_owned(),
                factor: 3.6,
                offset: 0.0,
            }],
        ),
        unit(
            "N.m",
            BaseUnit {
                kg: 1,
                m: 2,
                s: -2,
                ..si.clone()
            },
            vec![],
        ),
        unit("s", BaseUnit { s: 1, ..si }, vec![]),
    ]
}

fn co_simulation(model_identifier: &str) -> CoSimulation {
    CoSimulation {
        model_identifier: model_identifier.to_owned(),
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    }
}

fn log_categories() -> Vec<LogCategory> {
    ["logStatusWarning", "logStatusError", "logAll"]
        .into_iter()
        .map(|name| LogCategory {
            name: name.to_owned(),
            description: format!("messages of category {name}"),
        })
        .collect()
}

fn plant() -> ModelDescription {
    let state = |name: &str, vr: u32, unit: &str, display: &str| {
        ScalarVariable::real(name, vr)
            .causality(Causality::Output)
            .initial(Initial::Exact)
            .start_real(0.0)
            .unit(unit, Some(display))
            .depends_on(&[])
    };
    ModelDescription {
        model_name: "BicycleLPV".to_owned(),
        description: "Riderless bicycle, lateral dynamics, LPV in the speed v (eq. 2-4)".to_owned(),
        author: "riderless developers".to_owned(),
        version: "0.1.0".to_owned(),
        generation_tool: "riderless model-description example".to_owned(),
        co_simulation: co_simulation("BicycleLPV"),
        unit_definitions: units(),
        log_categories: log_categories(),
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.01,
        }),
        variables: vec![
            ScalarVariable::real("time", 0)
                .causality(Causality::Independent)
                .unit("s", None),
            ScalarVariable::real("v", 1)
                .causality(Causality::Input)
                .start_real(5.0)
                .unit("m/s", Some("km/h"))
                .range(Some(0.0), Some(10.0))
                .description("forward speed (the scheduling parameter)"),
            ScalarVariable::real("T_delta", 2)
                .causality(Causality::Input)
                .start_real(0.0)
                .unit("N.m", None)
                .description("steer torque"),
            ScalarVariable::real("T_phi", 3)
                .causality(Causality::Input)
                .start_real(0.0)
                .unit("N.m", None)
                .description("roll torque disturbance"),
            state("phi", 4, "rad", "deg").description("roll angle"),
            state("delta", 5, "rad", "deg").description("steer angle"),
            state("phi_dot", 6, "rad/s", "deg/s").description("roll rate"),
            state("delta_dot", 7, "rad/s", "deg/s").description("steer rate"),
            ScalarVariable::real("phi0", 8)
                .causality(Causality::Parameter)
                .variability(Variability::Fixed)
                .start_real(0.01)
                .unit("rad", Some("deg"))
                .description("initial roll angle"),
        ],
    }
}

fn controller() -> ModelDescription {
    let measured = |name: &str, vr: u32, unit: &str| {
        ScalarVariable::real(name, vr)
            .causality(Causality::Input)
            .variability(Variability::Continuous)
            .start_real(0.0)
            .unit(unit, None)
    };
    ModelDescription {
        model_name: "LPVController".to_owned(),
        description: "Gain-scheduled state feedback u = K(v) x, sampled".to_owned(),
        author: "riderless developers".to_owned(),
        version: "0.1.0".to_owned(),
        generation_tool: "riderless model-description example".to_owned(),
        co_simulation: co_simulation("LPVController"),
        unit_definitions: units(),
        log_categories: log_categories(),
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 0.01,
        }),
        variables: vec![
            measured("phi", 0, "rad"),
            measured("delta", 1, "rad"),
            measured("phi_dot", 2, "rad/s"),
            measured("delta_dot", 3, "rad/s"),
            measured("v", 4, "m/s").range(Some(0.0), Some(10.0)),
            // Computed inside doStep: no direct feedthrough from the inputs.
            ScalarVariable::real("T_delta", 5)
                .causality(Causality::Output)
                .unit("N.m", None)
                .depends_on(&[]),
            ScalarVariable::real("T_max", 6)
                .causality(Causality::Parameter)
                .variability(Variability::Tunable)
                .start_real(20.0)
                .unit("N.m", None)
                .range(Some(0.0), None),
            ScalarVariable::real("K_at_v", 7)
                .causality(Causality::CalculatedParameter)
                .variability(Variability::Fixed)
                .depends_on(&[("T_max", DependencyKind::Dependent)]),
            ScalarVariable::boolean("saturated", 0)
                .causality(Causality::Output)
                .depends_on(&[]),
            ScalarVariable::integer("schedule_segment", 0)
                .causality(Causality::Output)
                .depends_on(&[("v", DependencyKind::Dependent)]),
        ],
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".to_owned()));
    std::fs::create_dir_all(&dir)?;
    for md in [plant(), controller()] {
        let path = dir.join(format!("{}.xml", md.co_simulation.model_identifier));
        std::fs::write(&path, md.to_xml()?)?;
        println!("{} {}", md.guid()?, path.display());
    }
    Ok(())
}
