//! Link the system OpenBLAS (Debian: libopenblas-dev), which provides the BLAS
//! and LAPACK symbols that Clarabel's `sdp` feature calls.
//!
//! Clarabel's own `sdp-openblas` feature goes through `openblas-src`, whose build
//! dependency always compiles an HTTPS downloader (rustls and aws-lc) even when
//! only the system library is wanted; one link line does the same job offline.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-link-lib=dylib=openblas");
}
