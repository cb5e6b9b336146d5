//! The platforms an `.fmu` carries a binary for: the FMI 2.0 folder name, the Rust target,
//! how it is cross-built from a Linux host, and the toolchain it needs.

use std::path::Path;

/// How cargo is driven for a platform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builder {
    /// `cargo build`, linking with the system (or a cross) gcc.
    Cargo,
    /// `cargo zigbuild`: zig as the linker, for a glibc floor (linux64) or a Mach-O (darwin64).
    ZigBuild,
}

/// One platform of the FMI 2.0 `binaries/` folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The FMI 2.0 folder name under `binaries/`.
    pub folder: &'static str,
    /// The Rust target triple the artifact lands under (`target/<triple>/release`).
    pub triple: &'static str,
    /// What is passed as `--target`: the triple, with a glibc version for zig.
    pub cargo_target: &'static str,
    /// cargo or cargo-zigbuild.
    pub builder: Builder,
    /// File name prefix and extension of a cdylib on this platform.
    pub lib_prefix: &'static str,
    /// The binary's extension inside the `.fmu` (without the dot).
    pub extension: &'static str,
    /// Extra rustc flags for this target only (`CARGO_TARGET_<TRIPLE>_RUSTFLAGS`).
    pub rustflags: &'static str,
    /// A file the platform's C toolchain provides, and the Debian package that installs it.
    pub toolchain: Option<(&'static str, &'static str)>,
    /// A Mach-O binary: it records its own install name, which the build sets per model,
    /// and its linker-written UUID is replaced by one derived from its content.
    pub install_name: bool,
}

/// Every platform, in the order the `.fmu` lists them. The default build makes all of them.
pub const ALL: &[Platform] = &[
    // zig links against glibc 2.17's symbol versions, so the .so loads on RHEL 7 and later
    // instead of needing the build host's glibc (2.36 on Debian 12).
    Platform {
        folder: "linux64",
        triple: "x86_64-unknown-linux-gnu",
        cargo_target: "x86_64-unknown-linux-gnu.2.17",
        builder: Builder::ZigBuild,
        lib_prefix: "lib",
        extension: "so",
        rustflags: "",
        toolchain: None,
        install_name: false,
    },
    Platform {
        folder: "linux32",
        triple: "i686-unknown-linux-gnu",
        cargo_target: "i686-unknown-linux-gnu",
        builder: Builder::Cargo,
        lib_prefix: "lib",
        extension: "so",
        rustflags: "",
        toolchain: Some(("/usr/lib32/crt1.o", "gcc-multilib")),
        install_name: false,
    },
    // GNU ld writes the link time into the PE header unless told not to; without it two
    // builds of one commit differ.
    Platform {
        folder: "win64",
        triple: "x86_64-pc-windows-gnu",
        cargo_target: "x86_64-pc-windows-gnu",
        builder: Builder::Cargo,
        lib_prefix: "",
        extension: "dll",
        rustflags: "-C link-arg=-Wl,--no-insert-timestamp",
        toolchain: Some(("/usr/bin/x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64")),
        install_name: false,
    },
    Platform {
        folder: "win32",
        triple: "i686-pc-windows-gnu",
        cargo_target: "i686-pc-windows-gnu",
        builder: Builder::Cargo,
        lib_prefix: "",
        extension: "dll",
        rustflags: "-C link-arg=-Wl,--no-insert-timestamp",
        toolchain: Some(("/usr/bin/i686-w64-mingw32-gcc", "gcc-mingw-w64-i686")),
        install_name: false,
    },
    Platform {
        folder: "darwin64",
        triple: "x86_64-apple-darwin",
        cargo_target: "x86_64-apple-darwin",
        builder: Builder::ZigBuild,
        lib_prefix: "lib",
        extension: "dylib",
        rustflags: "",
        toolchain: None,
        install_name: true,
    },
];

impl Platform {
    /// The cdylib cargo writes for `crate_name`'s `<crate>-fmu` package.
    pub fn artifact_name(&self, crate_name: &str) -> String {
        format!("{}{crate_name}_fmu.{}", self.lib_prefix, self.extension)
    }

    /// The environment variable holding rustflags for this target only (host build scripts
    /// and proc macros keep their own flags).
    pub fn rustflags_variable(&self) -> String {
        format!(
            "CARGO_TARGET_{}_RUSTFLAGS",
            self.triple.to_uppercase().replace('-', "_")
        )
    }

    /// Checks that the Rust target and the C toolchain are installed; the error names the
    /// command or the package that installs what is missing.
    pub fn check_toolchain(&self, rust_sysroot: &Path) -> Result<(), String> {
        let rustlib = rust_sysroot.join("lib/rustlib").join(self.triple);
        if !rustlib.is_dir() {
            return Err(format!(
                "{}: the Rust target is not installed ({} is missing): rustup target add {} \
                 (bash packaging/build.sh does it)",
                self.folder,
                rustlib.display(),
                self.triple
            ));
        }
        if let Some((file, package)) = self.toolchain {
            if !Path::new(file).exists() {
                return Err(format!(
                    "{}: {file} is missing: install the Debian package {package} \
                     (bash packaging/build.sh does it)",
                    self.folder
                ));
            }
        }
        Ok(())
    }
}

/// Parses `--platforms`: a comma-separated list of folder names, or `all`.
pub fn parse_list(list: &str) -> Result<Vec<Platform>, String> {
    if list == "all" {
        return Ok(ALL.to_vec());
    }
    let names = || ALL.iter().map(|p| p.folder).collect::<Vec<_>>().join(", ");
    let mut chosen = Vec::new();
    for name in list.split(',') {
        let name = name.trim();
        let platform = ALL.iter().find(|p| p.folder == name).ok_or_else(|| {
            format!(
                "--platforms: unknown platform '{name}' in '{list}' (known: {}, or all)",
                names()
            )
        })?;
        if !chosen.contains(platform) {
            chosen.push(*platform);
        }
    }
    // The archive lists platforms in one order whatever order they were asked in,
    // so the same set always gives the same bytes.
    chosen.sort_by_key(|p| ALL.iter().position(|q| q == p));
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lists_in_canonical_order_and_names_unknown_platforms() {
        let folders = |l: &str| {
            parse_list(l)
                .map(|ps| ps.iter().map(|p| p.folder).collect::<Vec<_>>())
                .unwrap_or_default()
        };
        assert_eq!(
            folders("all"),
            ["linux64", "linux32", "win64", "win32", "darwin64"]
        );
        assert_eq!(folders("darwin64,win64,win64"), ["win64", "darwin64"]);
        let err = parse_list("win64,win128").unwrap_err();
        assert!(
            err.contains("'win128'") && err.contains("darwin64"),
            "{err}"
        );
        assert!(parse_list("").is_err());
    }

    #[test]
    fn rustflags_apply_to_the_target_only() {
        assert_eq!(
            ALL[2].rustflags_variable(),
            "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS"
        );
        assert_eq!(ALL[2].artifact_name("bicycle"), "bicycle_fmu.dll");
        assert_eq!(ALL[4].artifact_name("bicycle"), "libbicycle_fmu.dylib");
    }
}
