//! `cargo run --release -p packaging`: builds every FMU into `dist/` and prints a summary.
//!
//! For each model: build its cdylib with the `fmu-export` feature, write
//! `modelDescription.xml` from the model's Rust description (the same one the
//! binary derives its GUID from), generate `documentation/index.html`, zip.

mod archive;
mod cargo_build;
mod docs;

use archive::{write_zip, Entry};
use model_description::ModelDescription;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What packaging needs to know about one FMU.
struct FmuSpec {
    crate_name: &'static str,
    description: fn() -> ModelDescription,
    equations_html: fn() -> String,
}

const FMUS: &[FmuSpec] = &[FmuSpec {
    crate_name: "bicycle",
    description: bicycle::description,
    equations_html: bicycle::equations_html,
}];

/// The `.fmu` written for one model, for the summary.
struct Built {
    path: PathBuf,
    guid: String,
    variables: usize,
    bytes: u64,
}

fn package(workspace: &Path, dist: &Path, spec: &FmuSpec) -> Result<Built, String> {
    let desc = (spec.description)();
    let xml = desc
        .to_xml()
        .map_err(|e| format!("{}: {e}", spec.crate_name))?;
    let guid = desc
        .guid()
        .map_err(|e| format!("{}: {e}", spec.crate_name))?;
    let identifier = &desc.co_simulation.model_identifier;
    let so = cargo_build::build_cdylib(workspace, spec.crate_name)?;
    let binary = std::fs::read(&so).map_err(|e| format!("cannot read {}: {e}", so.display()))?;
    let html = docs::index_html(&desc, &guid, &(spec.equations_html)());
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
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    Ok(Built {
        path,
        guid,
        variables: desc.variables.len(),
        bytes,
    })
}

fn run(args: &[String]) -> Result<(), String> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .ok_or("packaging must sit one level below the workspace root")?
        .to_path_buf();
    let mut dist = workspace.join("dist");
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match arg.as_str() {
            "--dist" => {
                dist = PathBuf::from(rest.next().ok_or("--dist needs a directory")?);
            }
            "-h" | "--help" => {
                println!("usage: cargo run --release -p packaging [-- --dist DIR]\n\nBuilds every FMU into DIR (default: dist/).");
                return Ok(());
            }
            other => return Err(format!("unknown argument '{other}' (try --help)")),
        }
    }
    std::fs::create_dir_all(&dist).map_err(|e| format!("cannot create {}: {e}", dist.display()))?;
    let mut built = Vec::new();
    for spec in FMUS {
        built.push(package(&workspace, &dist, spec)?);
    }
    println!(
        "\nriderless: wrote {} FMU(s) into {}",
        built.len(),
        dist.display()
    );
    for b in &built {
        println!(
            "  {:<24} {:>8} bytes  {} variables  GUID {}",
            b.path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            b.bytes,
            b.variables,
            b.guid
        );
    }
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
