//! The terminal lines of a driver population (`evdyn sweep --population N`): one per fault
//! case, from the `population.csv` the sweep wrote (docs/populations.md).

use std::io::{self, Write};
use std::path::Path;

use evdyn_scenario::sweep::population;

/// Prints the fault cases of `out/population.csv`, if the sweep wrote one.
///
/// # Errors
/// I/O, or a malformed file.
pub fn print(w: &mut impl Write, out: &Path) -> io::Result<()> {
    let path = out.join(population::POPULATION_CSV);
    if !path.exists() {
        return Ok(());
    }
    let (cols, cases) = population::read_csv(&path).map_err(io::Error::other)?;
    writeln!(
        w,
        "driver population: controllable share per fault case, 95 % Clopper-Pearson interval, class \
         (C1: lower bound >= 99 %, C2: >= 90 %, else C3) -> {}",
        path.display()
    )?;
    for c in &cases {
        writeln!(w, "  {}", population::describe(&cols, c))?;
    }
    Ok(())
}
