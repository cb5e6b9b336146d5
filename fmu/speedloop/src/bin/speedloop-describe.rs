#![forbid(unsafe_code)]
//! Writes SpeedLoop's modelDescription.xml and documentation section (run by packaging).

fn main() -> std::process::ExitCode {
    model_description::describe_main(&speedloop::description(), &speedloop::equations_html())
}
