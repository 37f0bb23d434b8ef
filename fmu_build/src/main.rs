//! `cargo xtask`: builds the FMUs of this workspace.
//!
//! ```text
//! cargo xtask bundle [NAME...] [-- CARGO_ARGS...]   build and pack target/fmu/<id>.fmu and target/fmu/<id>/
//!                                                   (FMI 2.0), target/fmu/fmi3/<id>.fmu and target/fmu/fmi3/<id>/
//! cargo xtask md [NAME] [--fmi3]                    print modelDescription.xml (FMI 2.0, or 3.0) to stdout
//! cargo xtask list                                  list the FMUs this xtask knows
//! ```
//!
//! NAME is a modelIdentifier (`FullCar`) or a cargo package (`fullcar`),
//! case-insensitive; without one, every FMU of [`FMUS`]. The
//! generationDateAndTime is the current UTC time, or `SOURCE_DATE_EPOCH`
//! when set (reproducible archives).

mod error;
mod fmi;
mod package;
mod utc;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use model_description::Fmu;

use error::{bail, Context, Result};
use fmi::FmiVersion;
use utc::Utc;

/// One FMU built by this workspace. Adding an FMU is one entry in [`FMUS`].
#[derive(Debug)]
struct FmuCrate {
    /// Cargo package that builds the cdylib (`cargo build -p <package> --lib`).
    package: &'static str,
    /// Lib name of that package (`[lib] name`): cargo writes
    /// `lib<stem>.so` / `lib<stem>.dylib` / `<stem>.dll`.
    lib_stem: &'static str,
    /// The interface; its modelIdentifier names the `.fmu` and the binary.
    describe: fn() -> Fmu,
}

/// The FMUs of the workspace.
const FMUS: &[FmuCrate] = &[
    FmuCrate {
        package: "fullcar",
        lib_stem: "fullcar",
        describe: fullcar::model_description,
    },
    FmuCrate {
        package: "road_fmu",
        lib_stem: "road_fmu",
        describe: road::fmu::model_description,
    },
];

const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  bundle [NAME...] [-- CARGO_ARGS...]
        build the release cdylib(s) and write, with the same binary in both,
        the FMI 2.0 FMU target/fmu/<modelIdentifier>.fmu and the FMI 3.0 FMU
        target/fmu/fmi3/<modelIdentifier>.fmu, each with its extracted copy
        (target/fmu/<modelIdentifier>/, target/fmu/fmi3/<modelIdentifier>/);
        CARGO_ARGS are passed to `cargo build`, e.g. -- --offline
  md [NAME] [--fmi3]
        print the modelDescription.xml to stdout (FMI 2.0; FMI 3.0 with --fmi3)
  list
        list the FMUs: modelIdentifier, package, guid

NAME is a modelIdentifier or a package name (default: all FMUs; md: the first).
Honours CARGO_TARGET_DIR, and SOURCE_DATE_EPOCH for the generation time.";

fn main() -> ExitCode {
    let args: Vec<OsString> = std::env::args_os().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[OsString]) -> Result<()> {
    let args: Vec<String> = args
        .iter()
        .map(|a| {
            a.to_str()
                .map(str::to_owned)
                .ok_or_else(|| error::Error::msg(format!("argument {a:?} is not UTF-8")))
        })
        .collect::<Result<_>>()?;
    let (command, rest) = match args.split_first() {
        Some((c, rest)) => (c.as_str(), rest),
        None => {
            eprintln!("{USAGE}");
            bail!("no command given");
        }
    };
    let (words, cargo_args) = match rest.iter().position(|a| a == "--") {
        Some(i) => (&rest[..i], &rest[i + 1..]),
        None => (rest, &[][..]),
    };
    let (flags, names): (Vec<String>, Vec<String>) =
        words.iter().cloned().partition(|a| a.starts_with('-'));
    if flags.iter().any(|f| f == "-h" || f == "--help") {
        println!("{USAGE}");
        return Ok(());
    }
    let fmi3 = command == "md" && flags.iter().any(|f| f == "--fmi3");
    if let Some(flag) = flags.iter().find(|f| !(fmi3 && *f == "--fmi3")) {
        bail!("unknown option `{flag}` (try `cargo xtask help`)");
    }
    match command {
        "bundle" => bundle(&select(&names)?, cargo_args),
        "md" => {
            if names.len() > 1 || !cargo_args.is_empty() {
                bail!("`md` takes at most one NAME");
            }
            let selected = select(&names)?;
            let version = if fmi3 {
                FmiVersion::Fmi3
            } else {
                FmiVersion::Fmi2
            };
            print_md(selected[0], version)
        }
        "list" => {
            for f in FMUS {
                let fmu = (f.describe)();
                println!(
                    "{}\t{}\t{}",
                    fmu.co_simulation.model_identifier,
                    f.package,
                    fmu.guid()
                );
            }
            Ok(())
        }
        "help" | "-h" | "--help" => {
            println!("{USAGE}");
            Ok(())
        }
        other => bail!("unknown command `{other}` (try `cargo xtask help`)"),
    }
}

/// The table entries named by `names` (all when empty), in table order.
fn select(names: &[String]) -> Result<Vec<&'static FmuCrate>> {
    if names.is_empty() {
        return Ok(FMUS.iter().collect());
    }
    let mut selected = Vec::new();
    for name in names {
        let Some(f) = FMUS.iter().find(|f| {
            f.package.eq_ignore_ascii_case(name)
                || (f.describe)()
                    .co_simulation
                    .model_identifier
                    .eq_ignore_ascii_case(name)
        }) else {
            let known: Vec<String> = FMUS
                .iter()
                .map(|f| (f.describe)().co_simulation.model_identifier.to_string())
                .collect();
            bail!("no FMU named `{name}` (known: {})", known.join(", "));
        };
        if !selected.iter().any(|s: &&FmuCrate| std::ptr::eq(*s, f)) {
            selected.push(f);
        }
    }
    Ok(selected)
}

/// The interface of `f` as XML of `version`, with a message naming the
/// FMU on failure.
fn model_description_xml(f: &FmuCrate, version: FmiVersion, date: &str) -> Result<String> {
    let fmu = (f.describe)();
    version.xml(&fmu, date).with_context(|| {
        format!(
            "the interface of `{}` (package `{}`) is not a valid {} model description",
            fmu.co_simulation.model_identifier,
            f.package,
            version.name()
        )
    })
}

fn print_md(f: &FmuCrate, version: FmiVersion) -> Result<()> {
    let xml = model_description_xml(f, version, &Utc::now().xs_date_time())?;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(xml.as_bytes())
        .and_then(|()| out.flush())
        .context("writing to stdout")
}

/// The workspace root: fmu_build lives in `<root>/fmu_build`.
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu_build is inside the workspace")
        .to_path_buf()
}

/// CARGO_TARGET_DIR (relative to the current directory, as cargo reads
/// it) or `<root>/target`.
fn target_dir(root: &Path) -> Result<PathBuf> {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => {
            let dir = PathBuf::from(dir);
            Ok(if dir.is_absolute() {
                dir
            } else {
                std::env::current_dir()
                    .context("reading the current directory")?
                    .join(dir)
            })
        }
        _ => Ok(root.join("target")),
    }
}

fn cargo_build(root: &Path, target: &Path, selected: &[&FmuCrate], extra: &[String]) -> Result<()> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(root)
        .env("CARGO_TARGET_DIR", target)
        .args(["build", "--release", "--lib"]);
    for f in selected {
        cmd.args(["-p", f.package]);
    }
    cmd.args(extra);
    let shown = format!(
        "{} build --release --lib {}{}",
        cargo.to_string_lossy(),
        selected
            .iter()
            .map(|f| format!("-p {}", f.package))
            .collect::<Vec<_>>()
            .join(" "),
        extra.iter().map(|a| format!(" {a}")).collect::<String>()
    );
    eprintln!("fmu_build: {shown}");
    let status = cmd
        .status()
        .with_context(|| format!("could not run `{shown}`"))?;
    if !status.success() {
        bail!("`{shown}` failed ({status})");
    }
    Ok(())
}

fn bundle(selected: &[&FmuCrate], cargo_args: &[String]) -> Result<()> {
    let root = workspace_root();
    let target = target_dir(&root)?;
    let platforms = FmiVersion::ALL.map(|v| v.platform().map(|p| (v, p)));
    let platforms: Vec<(FmiVersion, &str)> = platforms.into_iter().collect::<Result<_>>()?;
    // Check every interface, in every version, before spending time on the build.
    let now = Utc::now();
    let date = now.xs_date_time();
    let described: Vec<(Fmu, Vec<String>)> = selected
        .iter()
        .map(|f| {
            let xmls = FmiVersion::ALL
                .iter()
                .map(|&v| model_description_xml(f, v, &date))
                .collect::<Result<_>>()?;
            Ok(((f.describe)(), xmls))
        })
        .collect::<Result<_>>()?;
    cargo_build(&root, &target, selected, cargo_args)?;

    let fmu_dir = target.join("fmu");
    for (f, (fmu, xmls)) in selected.iter().zip(&described) {
        let id = fmu.co_simulation.model_identifier;
        let lib_path = target
            .join("release")
            .join(package::cargo_library_file(f.lib_stem));
        let binary = package::read_library(&lib_path, f.package)?;
        check_exports(&binary, &lib_path, f.package)?;
        for (&(version, platform), xml) in platforms.iter().zip(xmls) {
            let out_dir = version.out_dir(&fmu_dir);
            std::fs::create_dir_all(&out_dir)
                .with_context(|| format!("creating {}", out_dir.display()))?;
            let fmu_path = out_dir.join(format!("{id}.fmu"));
            package::write_fmu(
                &fmu_path,
                &package::Contents {
                    model_identifier: id,
                    model_description_xml: xml,
                    platform,
                    binary: &binary,
                },
                now,
            )?;
            let folder = out_dir.join(id);
            package::extract(&fmu_path, &folder)?;
            let size = std::fs::metadata(&fmu_path).map(|m| m.len()).unwrap_or(0);
            eprintln!(
                "fmu_build: wrote {} ({}, {} KiB, guid {}, {} variables, binaries/{platform}/{}) \
                 and {}/",
                fmu_path.display(),
                version.name(),
                size.div_ceil(1024),
                fmu.guid(),
                fmu.variables.len(),
                package::fmu_binary_file(id),
                folder.display()
            );
        }
    }
    Ok(())
}

/// Every common and co-simulation function of both versions must be
/// exported: a master of either version resolves them when it loads the
/// binary, so an FMU with one missing cannot be used at all.
fn check_exports(binary: &[u8], lib_path: &Path, package: &str) -> Result<()> {
    for version in FmiVersion::ALL {
        let functions = version.functions();
        let missing = package::missing_exports(binary, functions);
        if missing.len() == functions.len() {
            bail!(
                "{} exports none of the {} functions (is the FMI layer of package `{package}` \
                 compiled in, with #[no_mangle] extern \"C\" functions?)",
                lib_path.display(),
                version.name()
            );
        }
        if !missing.is_empty() {
            bail!(
                "{} does not export {} of the {} co-simulation functions, so masters \
                 cannot load it: {}",
                lib_path.display(),
                missing.len(),
                version.name(),
                missing.join(", ")
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn every_fmu_of_the_table_is_valid_and_unique() {
        let mut ids = Vec::new();
        for f in FMUS {
            let fmu = (f.describe)();
            let id = fmu.co_simulation.model_identifier;
            for version in FmiVersion::ALL {
                let xml = model_description_xml(f, version, "2024-01-01T00:00:00Z")
                    .unwrap_or_else(|e| panic!("{e}"));
                assert!(xml.contains(&format!("modelIdentifier=\"{id}\"")));
            }
            let fmi3 = model_description_xml(f, FmiVersion::Fmi3, "").unwrap();
            assert!(
                fmi3.contains(&format!("instantiationToken=\"{}\"", fmu.guid())),
                "{id}: the FMI 3.0 token is the FMI 2.0 guid"
            );
            assert_eq!((f.describe)().guid(), fmu.guid(), "guid is deterministic");
            // target/fmu/fmi3 holds the FMI 3.0 FMUs, target/fmu/<id> the
            // extracted FMI 2.0 ones: they must not meet
            assert!(!id.eq_ignore_ascii_case("fmi3"), "{id}");
            ids.push(id.to_ascii_lowercase());
        }
        let n = ids.len();
        ids.sort();
        ids.dedup();
        assert_eq!(
            ids.len(),
            n,
            "modelIdentifiers are unique (case-insensitively)"
        );
    }

    #[test]
    fn selection() {
        assert_eq!(select(&[]).unwrap().len(), FMUS.len());
        let by_id = select(&args(&["FullCar"])).unwrap();
        let by_pkg = select(&args(&["fullcar", "FULLCAR"])).unwrap();
        assert_eq!(by_id.len(), 1);
        assert!(std::ptr::eq(by_id[0], by_pkg[0]));
        let e = select(&args(&["Nope"])).unwrap_err();
        assert!(e.chain()[0].contains("no FMU named `Nope`"), "{e}");
    }

    #[test]
    fn command_line_errors() {
        let os = |a: &[&str]| a.iter().map(OsString::from).collect::<Vec<_>>();
        for (a, msg) in [
            (&[][..], "no command given"),
            (&["frobnicate"][..], "unknown command `frobnicate`"),
            (&["bundle", "--fast"][..], "unknown option `--fast`"),
            (&["bundle", "--fmi3"][..], "unknown option `--fmi3`"),
            (&["md", "--fmi3", "--fmi2"][..], "unknown option `--fmi2`"),
            (
                &["md", "--fmi3", "A", "B"][..],
                "`md` takes at most one NAME",
            ),
            (
                &["md", "FullCar", "FullCar"][..],
                "`md` takes at most one NAME",
            ),
            (&["bundle", "Nope"][..], "no FMU named `Nope`"),
        ] {
            let e = run(&os(a)).unwrap_err();
            assert!(e.chain()[0].contains(msg), "{a:?}: {e}");
        }
        run(&os(&["help"])).unwrap();
        // the flag may stand before or after the NAME
        run(&os(&["md", "--fmi3", "Road"])).unwrap();
        run(&os(&["md", "Road", "--fmi3"])).unwrap();
    }

    #[test]
    fn both_versions_must_be_exported() {
        let library = |versions: &[FmiVersion]| -> Vec<u8> {
            let mut b = b"\x7fELF".to_vec();
            for f in versions.iter().flat_map(|v| v.functions()) {
                b.extend_from_slice(f.as_bytes());
                b.push(0);
            }
            b
        };
        let path = Path::new("libx.so");
        check_exports(&library(&FmiVersion::ALL), path, "x").unwrap();
        let e = check_exports(&library(&[FmiVersion::Fmi2]), path, "x").unwrap_err();
        assert!(
            e.chain()[0].contains("none of the FMI 3.0 functions"),
            "{e}"
        );
        let e = check_exports(&library(&[FmiVersion::Fmi3]), path, "x").unwrap_err();
        assert!(
            e.chain()[0].contains("none of the FMI 2.0 functions"),
            "{e}"
        );
        let mut partial = library(&FmiVersion::ALL);
        let at = partial
            .windows(11)
            .position(|w| w == b"fmi3DoStep\0")
            .unwrap();
        partial[at + 10] = b' ';
        let e = check_exports(&partial, path, "x").unwrap_err();
        assert!(
            e.chain()[0].ends_with(
                "FMI 3.0 co-simulation functions, so masters cannot load it: fmi3DoStep"
            ),
            "{e}"
        );
    }

    #[test]
    fn target_dir_rules() {
        let root = workspace_root();
        assert!(root.join("fmu_build").join("Cargo.toml").exists());
        // Only checks the default; CARGO_TARGET_DIR is the caller's.
        if std::env::var_os("CARGO_TARGET_DIR").is_none() {
            assert_eq!(target_dir(&root).unwrap(), root.join("target"));
        }
    }
}
