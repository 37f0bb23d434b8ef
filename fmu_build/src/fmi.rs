//! What differs between the FMI 2.0 and the FMI 3.0 FMU of one model: the
//! modelDescription.xml writer, the `binaries/` folder name, the functions
//! the binary must export, and where under `target/fmu` the FMU goes. The
//! binary itself is the same cdylib in both, exporting fmi2* and fmi3*.

use std::path::{Path, PathBuf};

use model_description::{Fmu, XmlError};

use crate::error::{bail, Result};

/// An FMI version `cargo xtask bundle` writes an FMU for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    /// Every version, in the order `bundle` writes them.
    pub const ALL: [FmiVersion; 2] = [FmiVersion::Fmi2, FmiVersion::Fmi3];

    /// `FMI 2.0` or `FMI 3.0`, for messages.
    pub fn name(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "FMI 2.0",
            FmiVersion::Fmi3 => "FMI 3.0",
        }
    }

    /// The modelDescription.xml of `fmu` in this version.
    pub fn xml(self, fmu: &Fmu, date: &str) -> Result<String, XmlError> {
        match self {
            FmiVersion::Fmi2 => fmu.to_xml(date),
            FmiVersion::Fmi3 => fmu.to_xml_fmi3(date),
        }
    }

    /// The folder under `binaries/` for the machine this runs on (the
    /// cdylib is built for the host).
    pub fn platform(self) -> Result<&'static str> {
        let (os, arch) = (std::env::consts::OS, std::env::consts::ARCH);
        match self {
            FmiVersion::Fmi2 => fmi2_platform(os, arch),
            FmiVersion::Fmi3 => fmi3_platform(os, arch),
        }
    }

    /// The folder of this version's FMUs: `target/fmu` itself for FMI 2.0
    /// (where they always were), `target/fmu/fmi3` for FMI 3.0, so both
    /// carry the plain `<modelIdentifier>.fmu` name.
    pub fn out_dir(self, fmu_dir: &Path) -> PathBuf {
        match self {
            FmiVersion::Fmi2 => fmu_dir.to_path_buf(),
            FmiVersion::Fmi3 => fmu_dir.join("fmi3"),
        }
    }

    /// The functions of the common and co-simulation API of this version.
    pub fn functions(self) -> &'static [&'static str] {
        match self {
            FmiVersion::Fmi2 => &FMI2_CS_FUNCTIONS,
            FmiVersion::Fmi3 => &FMI3_CS_FUNCTIONS,
        }
    }
}

fn fmi2_platform(os: &str, arch: &str) -> Result<&'static str> {
    Ok(match (os, arch) {
        ("linux", "x86_64") => "linux64",
        ("linux", "x86") => "linux32",
        ("macos", "x86_64" | "aarch64") => "darwin64",
        ("windows", "x86_64") => "win64",
        ("windows", "x86") => "win32",
        _ => bail!(
            "FMI 2.0 defines no binaries/ folder for {os}/{arch} \
             (only linux32/64, darwin64, win32/64)"
        ),
    })
}

/// The FMI 3.0 platform tuple `<arch>-<sys>` (FMI 3.0, section 2.5).
fn fmi3_platform(os: &str, arch: &str) -> Result<&'static str> {
    Ok(match (arch, os) {
        ("x86_64", "linux") => "x86_64-linux",
        ("x86", "linux") => "x86-linux",
        ("aarch64", "linux") => "aarch64-linux",
        ("x86_64", "macos") => "x86_64-darwin",
        ("aarch64", "macos") => "aarch64-darwin",
        ("x86_64", "windows") => "x86_64-windows",
        ("x86", "windows") => "x86-windows",
        ("aarch64", "windows") => "aarch64-windows",
        _ => bail!(
            "no FMI 3.0 platform tuple is known here for {os}/{arch} \
             (only x86, x86_64 and aarch64 on linux, darwin and windows)"
        ),
    })
}

/// Every function of the FMI 2.0 common and co-simulation API: masters
/// such as FMPy resolve all of them when loading the binary.
pub const FMI2_CS_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The functions fmi3Functions.h declares for all interface types, and
/// those of Co-Simulation (fmi3EnterStepMode, fmi3GetOutputDerivatives,
/// fmi3DoStep), in the header's order.
pub const FMI3_CS_FUNCTIONS: [&str; 64] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platforms() {
        assert_eq!(fmi2_platform("linux", "x86_64").unwrap(), "linux64");
        assert_eq!(fmi2_platform("macos", "aarch64").unwrap(), "darwin64");
        assert_eq!(fmi2_platform("windows", "x86_64").unwrap(), "win64");
        assert!(fmi2_platform("linux", "riscv64").is_err());
        assert_eq!(fmi3_platform("linux", "x86_64").unwrap(), "x86_64-linux");
        assert_eq!(fmi3_platform("macos", "aarch64").unwrap(), "aarch64-darwin");
        assert_eq!(fmi3_platform("windows", "x86").unwrap(), "x86-windows");
        assert!(fmi3_platform("linux", "riscv64").is_err());
        if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
            assert_eq!(FmiVersion::Fmi2.platform().unwrap(), "linux64");
            assert_eq!(FmiVersion::Fmi3.platform().unwrap(), "x86_64-linux");
        }
    }

    #[test]
    fn function_lists() {
        for v in FmiVersion::ALL {
            let prefix = match v {
                FmiVersion::Fmi2 => "fmi2",
                FmiVersion::Fmi3 => "fmi3",
            };
            let names = v.functions();
            assert!(names.iter().all(|f| f.starts_with(prefix)), "{v:?}");
            let mut unique = names.to_vec();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), names.len(), "{v:?}: no name twice");
        }
    }

    #[test]
    fn folders() {
        let dir = Path::new("t").join("fmu");
        assert_eq!(FmiVersion::Fmi2.out_dir(&dir), dir);
        assert_eq!(FmiVersion::Fmi3.out_dir(&dir), dir.join("fmi3"));
    }
}
