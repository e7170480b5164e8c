//! `evdyn-validation`: writes `docs/validation.md` and the figures of the paper's cases
//! (`--write FILE`, figures under FILE's directory in `figures/`), or checks that FILE holds
//! exactly the numbers computed now (`--check FILE`; exit 1 when it differs).

use std::path::Path;
use std::process::ExitCode;

use evdyn_tests::validation::{self, PAPER_CASES};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mode, file) = match args.as_slice() {
        [m, f] if m == "--write" || m == "--check" => (m.as_str(), Path::new(f)),
        _ => {
            eprintln!("usage: evdyn-validation --write FILE | --check FILE");
            return ExitCode::from(2);
        }
    };
    let cases: Vec<_> = PAPER_CASES.iter().map(|n| validation::paper_case(n)).collect();
    let sections = validation::sections(&cases);
    let md = validation::markdown(&sections, &cases);
    let failed: usize = sections
        .iter()
        .map(|s| s.checks.iter().filter(|c| !c.pass).count())
        .sum();
    if mode == "--check" {
        return match std::fs::read_to_string(file) {
            Ok(have) if have == md => {
                eprintln!("{} is current ({failed} failing checks)", file.display());
                ExitCode::from(u8::from(failed > 0))
            }
            Ok(_) => {
                eprintln!(
                    "{} differs from the computed numbers; regenerate: {}",
                    file.display(),
                    validation::COMMAND
                );
                ExitCode::from(1)
            }
            Err(e) => {
                eprintln!("{}: {e}", file.display());
                ExitCode::from(2)
            }
        };
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let write = |path: &Path, text: &str| -> std::io::Result<()> {
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, text)?;
        std::fs::rename(&tmp, path)
    };
    let result = (|| -> Result<(), String> {
        std::fs::create_dir_all(dir.join("figures")).map_err(|e| e.to_string())?;
        for c in &cases {
            let svg = validation::figure(c)?;
            let path = dir.join(validation::figure_path(c.name));
            write(&path, &svg).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        write(file, &md).map_err(|e| format!("{}: {e}", file.display()))
    })();
    match result {
        Ok(()) => {
            eprintln!(
                "wrote {} and {} figures ({failed} failing checks)",
                file.display(),
                cases.len()
            );
            ExitCode::from(u8::from(failed > 0))
        }
        Err(e) => {
            eprintln!("evdyn-validation: {e}");
            ExitCode::from(2)
        }
    }
}
