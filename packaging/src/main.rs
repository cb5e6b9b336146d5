#![forbid(unsafe_code)]
//! `cargo run --release -p packaging [-- options]`: the main job. Prepares the gain
//! schedule, builds every FMU and the closed-loop SSP into `dist/`, prints a summary.
//!
//! For each model: build its FMU binary (the `<crate>-fmu` cdylib); run its
//! `describe` binary (same sources, same embedded schedule) for
//! `modelDescription.xml`; generate `documentation/index.html`; zip.

mod archive;
mod cargo_build;
mod docs;
mod schedule;
mod ssp;

use archive::{write_zip, Entry};
use model_description::ModelDescription;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The model crates, in build order.
const MODEL_CRATES: &[&str] = &["bicycle", "controller"];

/// The `.fmu` written for one model.
struct Built {
    path: PathBuf,
    description: ModelDescription,
    guid: String,
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

fn package(
    workspace: &Path,
    dist: &Path,
    crate_name: &str,
    env: cargo_build::BuildEnv<'_>,
) -> Result<Built, String> {
    let so = cargo_build::build_cdylib(workspace, crate_name, env)?;
    let scratch = dist.join(format!(".{crate_name}"));
    std::fs::create_dir_all(&scratch)
        .map_err(|e| format!("cannot create {}: {e}", scratch.display()))?;
    cargo_build::describe(workspace, crate_name, env, &scratch)?;
    let read = |name: &str| {
        std::fs::read_to_string(scratch.join(name))
            .map_err(|e| format!("cannot read {}: {e}", scratch.join(name).display()))
    };
    let xml = read("modelDescription.xml")?;
    let section = read("documentation_section.html")?;
    std::fs::remove_dir_all(&scratch)
        .map_err(|e| format!("cannot remove {}: {e}", scratch.display()))?;
    let (description, guid) =
        model_description::parse_xml(&xml).map_err(|e| format!("{crate_name}: {e}"))?;
    let binary = std::fs::read(&so).map_err(|e| format!("cannot read {}: {e}", so.display()))?;
    let html = docs::index_html(&description, &guid, &section);
    let identifier = description.co_simulation.model_identifier.clone();
    let entries = [
        Entry {
            path: "modelDescription.xml".into(),
            bytes: xml.into_bytes(),
        },
        Entry {
            path: format!("binaries/linux64/{identifier}.so"),
            bytes: binary,
        },
        Entry {
            path: "documentation/index.html".into(),
            bytes: html.into_bytes(),
        },
    ];
    let path = dist.join(format!("{identifier}.fmu"));
    write_zip(&path, &entries)?;
    Ok(Built {
        path,
        description,
        guid,
    })
}

/// The closed loop: plant and controller wired by name, test B's initial roll.
fn closed_loop(dist: &Path, plant: &Built, controller: &Built) -> Result<PathBuf, String> {
    let components = [
        ssp::Component {
            name: "bicycle",
            source: format!("resources/{}", file_name(&plant.path)),
            description: &plant.description,
        },
        ssp::Component {
            name: "controller",
            source: format!("resources/{}", file_name(&controller.path)),
            description: &controller.description,
        },
    ];
    // The paper's test B starts at -2.25 deg roll and 1.7 m/s.
    let parameters = [
        ssp::Parameter {
            component: "bicycle",
            variable: "phi_0",
            value: (-2.25f64).to_radians(),
        },
        ssp::Parameter {
            component: "bicycle",
            variable: "v",
            value: 1.7,
        },
        ssp::Parameter {
            component: "controller",
            variable: "v",
            value: 1.7,
        },
    ];
    let ssd = ssp::system_structure("BicycleClosedLoop", &components, &parameters, 15.0)?;
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    let entries = [
        Entry {
            path: "SystemStructure.ssd".into(),
            bytes: ssd.into_bytes(),
        },
        Entry {
            path: components[0].source.clone(),
            bytes: read(&plant.path)?,
        },
        Entry {
            path: components[1].source.clone(),
            bytes: read(&controller.path)?,
        },
    ];
    let path = dist.join("BicycleClosedLoop.ssp");
    write_zip(&path, &entries)?;
    Ok(path)
}

/// `dist/bicycles/NAME.ssv`, BicycleLPV's canonical parameters for each shipped
/// bicycle (and the packaged one, if it is the user's), and `dist/bicycle.json`,
/// the packaged bicycle's analysis for its eigenvalue figure.
fn bicycle_files(dist: &Path, packaged: &lpv::Bicycle) -> Result<String, String> {
    let folder = dist.join("bicycles");
    std::fs::create_dir_all(&folder)
        .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    let mut bicycles = Vec::new();
    for (name, _) in lpv::bicycle::SHIPPED {
        match lpv::Bicycle::shipped(name) {
            Some(Ok(b)) => bicycles.push(b),
            Some(Err(e)) => return Err(format!("the shipped bicycle {name}: {e}")),
            None => return Err(format!("the shipped bicycle {name} is not found by name")),
        }
    }
    if !bicycles.iter().any(|b| b.name == packaged.name) {
        bicycles.push(packaged.clone());
    }
    for b in &bicycles {
        let parameters = b.canonical.parameters();
        let values: Vec<(&str, f64)> = parameters.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        let path = folder.join(format!("{}.ssv", b.name));
        std::fs::write(&path, ssp::parameter_values(&b.name, &values)?)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let analysis = synth::bicycle_cli::Analysis::of(packaged.clone(), 10.0, 0.05);
    synth::bicycle_cli::write_json(&analysis, &dist.join("bicycle.json"))
        .map_err(|e| e.to_string())?;
    let names: Vec<&str> = bicycles.iter().map(|b| b.name.as_str()).collect();
    Ok(format!(
        "{:<24} BicycleLPV's parameters for {}; bicycle.json: the {} bicycle's analysis",
        "bicycles/*.ssv",
        names.join(", "),
        packaged.name
    ))
}

fn usage() -> String {
    format!(
        "usage: cargo run --release -p packaging [-- [--dist DIR] [synthesis options]]\n\n\
         Builds BicycleLPV.fmu, LPVController.fmu and BicycleClosedLoop.ssp into DIR (default dist/).\n\
         Without synthesis options the controller embeds the committed default schedule\n\
         (synth/schedule/default.json) after verifying it; with any, it embeds a new\n\
         synthesis for those settings. The synthesis options are synth's:\n\n{}",
        synth::cli::usage()
    )
}

fn run(args: &[String]) -> Result<(), String> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .ok_or("packaging must sit one level below the workspace root")?
        .to_path_buf();
    let mut dist = workspace.join("dist");
    let mut synth_args = Vec::new();
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match arg.as_str() {
            "--dist" => dist = PathBuf::from(rest.next().ok_or("--dist needs a directory")?),
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(());
            }
            "--out" => {
                return Err(
                    "--out is packaging's to choose: the schedule goes to DIST/schedule.json"
                        .into(),
                )
            }
            _ => synth_args.push(arg.clone()),
        }
    }
    std::fs::create_dir_all(&dist).map_err(|e| format!("cannot create {}: {e}", dist.display()))?;
    let dist = dist
        .canonicalize()
        .map_err(|e| format!("{}: {e}", dist.display()))?;
    let schedule = schedule::prepare(&workspace, &dist, &synth_args)?;
    let env: &[(&str, &Path)] = &[("RIDERLESS_SCHEDULE", &schedule.path)];
    let mut built = Vec::new();
    for crate_name in MODEL_CRATES {
        built.push(package(&workspace, &dist, crate_name, env)?);
    }
    let ssp = closed_loop(&dist, &built[0], &built[1])?;
    let bicycles = bicycle_files(&dist, &schedule.bicycle)?;

    println!("\nriderless: wrote into {}", dist.display());
    println!("  schedule.json            {}", schedule.summary);
    for b in &built {
        let bytes = std::fs::metadata(&b.path).map_or(0, |m| m.len());
        println!(
            "  {:<24} {bytes:>8} bytes  {} variables  GUID {}",
            file_name(&b.path),
            b.description.variables.len(),
            b.guid
        );
    }
    println!(
        "  {:<24} plant and controller wired by name, test B's initial state",
        file_name(&ssp)
    );
    println!("  {bicycles}");
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("packaging: {e}");
            ExitCode::FAILURE
        }
    }
}
