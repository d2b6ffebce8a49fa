//! `handctl bench target`'s report as text and as the Markdown tables of
//! docs/performance.md.

use crate::runs::bench::{BenchReport, PROBE_CALLS};

impl BenchReport {
    /// The report as Markdown tables (docs/performance.md's target section).
    pub fn markdown(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "Instructions of the release firmware under QEMU `mps2-an386` with `-icount shift=0` \
             (one counter tick = {} instructions; worst cases to one tick).\n",
            self.instructions_per_tick
        );
        for s in &self.scenarios {
            let _ = writeln!(
                out,
                "**{}**{}\n",
                s.scenario,
                if s.passed { "" } else { " (its checks failed)" }
            );
            let _ = writeln!(
                out,
                "| stage | calls | mean | worst |\n|---|---:|---:|---:|"
            );
            for f in &s.stages {
                let _ = writeln!(
                    out,
                    "| {} | {} | {:.0} | {} |",
                    f.stage, f.calls, f.mean_instructions, f.max_instructions
                );
            }
            if let Some(ms) = s.first_sample_ms {
                let _ = writeln!(out, "\nFirst streamed sample {ms} ms after the request.");
            }
            if let Some(fp) = s.footprint {
                let _ = writeln!(
                    out,
                    "\nStack high-water mark after the run: {} of {} bytes.",
                    fp.stack_peak_bytes, fp.stack_size_bytes
                );
            }
            let _ = writeln!(out);
        }
        let _ = writeln!(
            out,
            "**Probes** ({PROBE_CALLS} calls each, fixed varied input)\n"
        );
        let _ = writeln!(out, "| stage | mean | worst |\n|---|---:|---:|");
        for f in &self.probes {
            let _ = writeln!(
                out,
                "| {} | {:.0} | {} |",
                f.stage, f.mean_instructions, f.max_instructions
            );
        }
        let size_line = |s: &crate::runs::bench::SizeReport| {
            format!(
                "flash {} bytes (vector table {}, text {}, rodata {}, data {}); static RAM {} bytes (data {}, bss {}, uninit {}).",
                s.flash,
                s.vector_table,
                s.text,
                s.rodata,
                s.data,
                s.static_ram,
                s.data,
                s.bss,
                s.uninit
            )
        };
        let _ = writeln!(out, "\n**Size**: {}\n", size_line(&self.size));
        for board in &self.boards {
            let _ = writeln!(
                out,
                "**Size on the {}** (the same application on its HAL, measured, not run): {}\n",
                board.board,
                size_line(&board.size)
            );
        }
        let _ = writeln!(
            out,
            "**Budgets**\n\n| what | worst | where | budget | holds |\n|---|---:|---|---:|---|"
        );
        for b in &self.budgets {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} |",
                b.what,
                b.worst,
                b.at,
                b.budget,
                if b.holds { "yes" } else { "**no**" }
            );
        }
        out
    }

    /// A short text summary.
    pub fn summary(&self) -> String {
        let mut out = self.markdown();
        out.push_str(&format!(
            "\nbench: {} of {} budgets hold\n",
            self.budgets.iter().filter(|b| b.holds).count(),
            self.budgets.len()
        ));
        out
    }
}
