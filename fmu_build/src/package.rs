//! The FMU archive: export check, zip writing and the extracted copy (what
//! differs between FMI versions is in [`crate::fmi`]).

use std::collections::HashSet;
use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

use crate::error::{bail, Context, Result};
use crate::utc::Utc;

/// The file cargo writes for the cdylib whose lib name is `stem`:
/// `libfullcar.so`, `libfullcar.dylib` or `fullcar.dll`.
pub fn cargo_library_file(stem: &str) -> String {
    format!(
        "{}{stem}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    )
}

/// The binary's name inside the FMU: the modelIdentifier, no `lib` prefix.
pub fn fmu_binary_file(model_identifier: &str) -> String {
    format!("{model_identifier}{}", std::env::consts::DLL_SUFFIX)
}

/// The FMI functions whose NUL-terminated names do not occur in `binary`.
///
/// A cheap stand-in for reading the dynamic symbol table: an exported
/// function's name is stored NUL-terminated in the string table (ELF
/// `.dynstr`, Mach-O with a leading `_`, PE export names), while Rust
/// string literals such as log messages are not NUL-terminated. So a
/// missing name is certainly not exported; a present one almost surely is.
pub fn missing_exports(binary: &[u8], functions: &[&'static str]) -> Vec<&'static str> {
    let mut found: HashSet<&[u8]> = HashSet::new();
    let mut i = 0;
    while let Some(off) = find(&binary[i..], b"fmi") {
        let start = i + off;
        let len = binary[start..]
            .iter()
            .take_while(|b| b.is_ascii_alphanumeric() || **b == b'_')
            .count();
        let end = start + len;
        if binary.get(end) == Some(&0) {
            found.insert(&binary[start..end]);
        }
        i = end.max(start + 1);
    }
    functions
        .iter()
        .copied()
        .filter(|f| !found.contains(f.as_bytes()))
        .collect()
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// What goes into one FMU.
pub struct Contents<'a> {
    pub model_identifier: &'a str,
    pub model_description_xml: &'a str,
    pub platform: &'a str,
    pub binary: &'a [u8],
}

impl Contents<'_> {
    /// Zip entries in order: (name, is_dir, data, unix mode).
    fn entries(&self) -> Vec<(String, bool, &[u8], u32)> {
        let bin_dir = format!("binaries/{}/", self.platform);
        vec![
            (
                "modelDescription.xml".to_string(),
                false,
                self.model_description_xml.as_bytes(),
                0o644,
            ),
            ("binaries/".to_string(), true, &[][..], 0o755),
            (bin_dir.clone(), true, &[][..], 0o755),
            (
                format!("{bin_dir}{}", fmu_binary_file(self.model_identifier)),
                false,
                self.binary,
                0o755,
            ),
        ]
    }
}

/// Writes the FMU archive to `path` (through a temporary file renamed into
/// place, so a master never sees a half-written FMU).
pub fn write_fmu(path: &Path, contents: &Contents<'_>, time: Utc) -> Result<()> {
    let tmp = sibling(path, ".tmp");
    let result = (|| -> Result<()> {
        let file = fs::File::create(&tmp).context("creating the file")?;
        let mut zip = ZipWriter::new(std::io::BufWriter::new(file));
        let mut options =
            SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
        // DOS time has no years before 1980 or after 2107: keep the default then.
        if let Ok(t) = zip::DateTime::from_date_and_time(
            u16::try_from(time.year).unwrap_or(0),
            time.month,
            time.day,
            time.hour,
            time.minute,
            time.second,
        ) {
            options = options.last_modified_time(t);
        }
        for (name, is_dir, data, mode) in contents.entries() {
            let options = options.unix_permissions(mode);
            if is_dir {
                zip.add_directory(name.as_str(), options)
                    .with_context(|| format!("adding {name}"))?;
            } else {
                zip.start_file(name.as_str(), options)
                    .with_context(|| format!("adding {name}"))?;
                zip.write_all(data)
                    .with_context(|| format!("writing {name}"))?;
            }
        }
        zip.finish()
            .context("finishing the archive")?
            .flush()
            .context("flushing the archive")?;
        fs::rename(&tmp, path).context("moving it into place")?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Unzips the FMU at `fmu` into the folder `dir` (replacing it), so that
/// the folder is exactly what a master would extract. Checks every
/// entry's CRC on the way, which verifies the archive just written.
pub fn extract(fmu: &Path, dir: &Path) -> Result<()> {
    let tmp = sibling(dir, ".tmp");
    let result = (|| -> Result<()> {
        if tmp.exists() {
            fs::remove_dir_all(&tmp).with_context(|| format!("removing {}", tmp.display()))?;
        }
        let file = fs::File::open(fmu).context("opening the archive")?;
        let mut zip = ZipArchive::new(file).context("reading the archive")?;
        for i in 0..zip.len() {
            let mut entry = zip.by_index(i)?;
            let name = entry.name()?.into_owned();
            let Some(rel) = entry.enclosed_name() else {
                bail!("unsafe entry name {name:?}");
            };
            let out = tmp.join(rel);
            if entry.is_dir() {
                fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
                continue;
            }
            if let Some(parent) = out.parent() {
                fs::create_dir_all(parent)
                    .with_context(|| format!("creating {}", parent.display()))?;
            }
            let mut data = Vec::with_capacity(entry.size() as usize);
            entry
                .read_to_end(&mut data)
                .with_context(|| format!("decompressing {name}"))?;
            fs::write(&out, &data).with_context(|| format!("writing {}", out.display()))?;
            #[cfg(unix)]
            if let Some(mode) = entry.unix_mode() {
                use std::os::unix::fs::PermissionsExt;
                fs::set_permissions(&out, fs::Permissions::from_mode(mode & 0o777))
                    .with_context(|| format!("setting permissions of {}", out.display()))?;
            }
        }
        if dir.exists() {
            fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
        }
        fs::rename(&tmp, dir).context("moving it into place")?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_dir_all(&tmp);
    }
    result.with_context(|| format!("extracting {} into {}", fmu.display(), dir.display()))
}

/// `path` with `suffix` appended to its file name.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    path.with_file_name(name)
}

/// Reads the built library, with a hint when it is missing.
pub fn read_library(path: &Path, package: &str) -> Result<Vec<u8>> {
    fs::read(path).with_context(|| {
        format!(
            "reading {} (the cdylib of package `{package}`: does its Cargo.toml have \
             crate-type = [\"cdylib\", ...] and that lib name?)",
            path.display()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::{FMI2_CS_FUNCTIONS, FMI3_CS_FUNCTIONS};

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fmu_build-test-{}-{tag}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn fake_library() -> Vec<u8> {
        let mut b = b"\x7fELF junk fmi2DoStep: not a symbol ".to_vec();
        for f in FMI2_CS_FUNCTIONS {
            b.extend_from_slice(f.as_bytes());
            b.push(0);
        }
        b
    }

    #[test]
    fn library_names() {
        if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
            assert_eq!(cargo_library_file("fullcar"), "libfullcar.so");
            assert_eq!(fmu_binary_file("FullCar"), "FullCar.so");
        }
    }

    #[test]
    fn export_check() {
        let all = &FMI2_CS_FUNCTIONS;
        assert!(missing_exports(&fake_library(), all).is_empty());
        let mut lib = fake_library();
        // Without its terminating NUL the name is not a symbol.
        let pos = find(&lib, b"fmi2CancelStep\0").unwrap();
        lib[pos + "fmi2CancelStep".len()] = b' ';
        assert_eq!(missing_exports(&lib, all), ["fmi2CancelStep"]);
        // A log message without NUL does not count.
        assert_eq!(missing_exports(b"fmi2DoStep: bad step", all).len(), 34);
        assert_eq!(missing_exports(b"", all).len(), 34);
        // The FMI 3.0 names are told apart from the FMI 2.0 ones.
        let fmi3 = &FMI3_CS_FUNCTIONS;
        assert_eq!(missing_exports(&fake_library(), fmi3).len(), fmi3.len());
        let mut both = fake_library();
        both.extend_from_slice(b"_fmi3DoStep\0fmi3GetFloat64\0");
        let missing = missing_exports(&both, fmi3);
        assert_eq!(missing.len(), fmi3.len() - 2);
        assert!(!missing.contains(&"fmi3DoStep") && !missing.contains(&"fmi3GetFloat64"));
    }

    #[test]
    fn archive_round_trip() {
        let dir = temp_dir("zip");
        let fmu_path = dir.join("Demo.fmu");
        let binary = fake_library();
        let xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription/>\n";
        let contents = Contents {
            model_identifier: "Demo",
            model_description_xml: xml,
            platform: "linux64",
            binary: &binary,
        };
        let time = Utc::from_unix(1_709_251_198);
        write_fmu(&fmu_path, &contents, time).unwrap();
        assert!(!dir.join("Demo.fmu.tmp").exists());

        let mut zip = ZipArchive::new(fs::File::open(&fmu_path).unwrap()).unwrap();
        let names: Vec<String> = (0..zip.len())
            .map(|i| zip.by_index(i).unwrap().name().unwrap().into_owned())
            .collect();
        let bin_name = format!("binaries/linux64/Demo{}", std::env::consts::DLL_SUFFIX);
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                "binaries/",
                "binaries/linux64/",
                bin_name.as_str()
            ]
        );
        let mut md = zip.by_name("modelDescription.xml").unwrap();
        assert_eq!(md.compression(), CompressionMethod::Deflated);
        let mut text = String::new();
        md.read_to_string(&mut text).unwrap();
        assert_eq!(text, xml);
        drop(md);
        let bin = zip.by_name(&bin_name).unwrap();
        assert_eq!(bin.unix_mode().map(|m| m & 0o777), Some(0o755));
        let t = bin.last_modified().unwrap();
        assert_eq!(
            (
                t.year(),
                t.month(),
                t.day(),
                t.hour(),
                t.minute(),
                t.second()
            ),
            (2024, 2, 29, 23, 59, 58)
        );
        drop(bin);

        let out = dir.join("Demo");
        fs::create_dir_all(out.join("stale")).unwrap();
        extract(&fmu_path, &out).unwrap();
        assert!(!out.join("stale").exists(), "the folder is replaced");
        assert_eq!(
            fs::read_to_string(out.join("modelDescription.xml")).unwrap(),
            xml
        );
        assert_eq!(fs::read(out.join(&bin_name)).unwrap(), binary);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = fs::metadata(out.join(&bin_name))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o755);
        }
        // Rewriting over an existing FMU works.
        write_fmu(&fmu_path, &contents, time).unwrap();
        extract(&fmu_path, &out).unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_destination_is_a_clear_error() {
        let dir = temp_dir("err");
        let e = write_fmu(
            &dir.join("no/such/dir/X.fmu"),
            &Contents {
                model_identifier: "X",
                model_description_xml: "",
                platform: "linux64",
                binary: b"",
            },
            Utc::from_unix(0),
        )
        .unwrap_err();
        assert!(e.chain()[0].starts_with("writing "), "{e}");
        assert_eq!(e.chain()[1], "creating the file");
        fs::remove_dir_all(&dir).unwrap();
    }
}
