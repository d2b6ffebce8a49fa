//! The numbers the documents quote from the code: the acceptance filters a
//! board must set, the board trait, the outbox, the budgets. Each is read
//! from the document and compared with the code, so a change to one that
//! forgets the other fails here.

use handctl_core::controller::RECOMMENDED_OUTBOX;
use handctl_core::wire::{Direction, MessageKind};
use handctl_host_sim::runs::bench::budget;
use std::collections::BTreeSet;
use std::path::Path;

fn read(path: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::read_to_string(root.join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn received_ids() -> BTreeSet<u16> {
    MessageKind::TO_CONTROLLER
        .iter()
        .map(|kind| kind.can_id(handctl_core::wire::NodeId::DEFAULT))
        .collect()
}

/// The identifiers of the filter table in docs/architecture.md: its rows
/// are `` | `0x011` | `` or `` | `0x021`, `0x029` | ``.
fn documented_filter_ids(doc: &str) -> BTreeSet<u16> {
    let table = doc
        .split("| identifiers | messages |")
        .nth(1)
        .expect("the filter table");
    let mut ids = BTreeSet::new();
    for row in table.lines().skip(2).take_while(|l| l.starts_with('|')) {
        let cell = row.split('|').nth(1).unwrap().trim();
        for part in cell.split(',') {
            let hex = part.trim().trim_matches('`').trim_start_matches("0x");
            ids.insert(u16::from_str_radix(hex, 16).unwrap());
        }
    }
    ids
}

#[test]
fn the_documented_acceptance_filters_are_the_catalogues() {
    let doc = read("docs/architecture.md");
    assert_eq!(documented_filter_ids(&doc), received_ids());
    // The five mask filters the document proposes pass exactly these.
    let filters = [
        (0x011, 0x7F7),
        (0x021, 0x7E7),
        (0x101, 0x7E7),
        (0x121, 0x7F7),
        (0x131, 0x7FF),
    ];
    for (id, mask) in filters {
        assert!(doc.contains(&format!("`0x{id:03X}` with mask `0x{mask:03X}`")));
    }
    let passed: BTreeSet<u16> = (0..0x800u16)
        .filter(|id| filters.iter().any(|&(f, mask)| id & mask == f))
        .collect();
    assert_eq!(passed, received_ids());
    // And the list is every message the controller receives.
    let to_controller = MessageKind::ALL
        .iter()
        .filter(|k| k.direction() == Direction::ToController)
        .count();
    assert_eq!(MessageKind::TO_CONTROLLER.len(), to_controller);
}

/// `Trait::item` for every `fn` of every `pub trait` in `text`.
fn trait_items(text: &str) -> BTreeSet<String> {
    let mut items = BTreeSet::new();
    for block in text.split("pub trait ").skip(1) {
        let name = block.split([' ', '{']).next().unwrap().to_string();
        let body = block.split("\n}").next().unwrap();
        for line in body.lines().skip(1) {
            if let Some(rest) = line.trim().strip_prefix("fn ") {
                items.insert(format!("{name}::{}", rest.split('(').next().unwrap()));
            }
        }
    }
    items
}

#[test]
fn the_documented_board_capabilities_are_the_firmwares() {
    let doc = read("docs/architecture.md");
    let section = doc.split("**A board.**").nth(1).expect("the board section");
    let code = trait_items(&read("firmware/app/src/capabilities.rs"));
    assert_eq!(
        trait_items(
            section
                .split("```rust")
                .nth(1)
                .unwrap()
                .split("```")
                .next()
                .unwrap()
        ),
        code
    );
    assert!(code.len() >= 3, "{code:?}");
}

#[test]
fn the_documented_outbox_and_budgets_are_the_codes() {
    assert!(read("docs/architecture.md").contains(&format!(
        "`Outbox<RECOMMENDED_OUTBOX>` ({RECOMMENDED_OUTBOX} frames)"
    )));
    assert!(read("core/src/controller/outbox.rs").contains(&format!(
        "[`crate::controller::RECOMMENDED_OUTBOX`] ({RECOMMENDED_OUTBOX}) frames"
    )));
    let memory = read("firmware/mps2-an386/memory.x");
    let kib = |bytes: u64| bytes / 1024;
    assert!(
        memory.contains(&format!(
            "flash {} KiB, static RAM {} KiB,\n   stack {} KiB",
            kib(budget::FLASH),
            kib(budget::STATIC_RAM),
            kib(budget::STACK)
        )),
        "firmware/mps2-an386/memory.x names other budgets than handctl bench target checks"
    );
}

/// The figures of a `docs/validation.md` table row: the numbers of its cells
/// after the first, in order (a cell `1.211 (0.517)` gives both).
fn row_figures(doc: &str, first_cell: &str) -> Vec<f64> {
    let row = doc
        .lines()
        .find(|line| line.starts_with(&format!("| {first_cell} |")))
        .unwrap_or_else(|| panic!("docs/validation.md has no row {first_cell:?}"));
    row.split(['|', '(', ')', ' '])
        .skip(1)
        .filter_map(|cell| cell.parse::<f64>().ok())
        .collect()
}

/// One line of prose: the document's words with its line breaks folded.
fn folded(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn the_accuracy_figures_of_the_kinematics_are_the_validations() {
    let validation = read("docs/validation.md");
    let kinematics = folded(&read("docs/kinematics.md"));
    let scenarios = [
        "cylinder rotating about z",
        "free cylinder rotating about its axis",
        "parallelepiped translating and turning",
    ];
    // dimension, position, orientation worst, its rms, joints, steps held.
    let case_1: Vec<Vec<f64>> = scenarios
        .iter()
        .map(|s| row_figures(&validation, &format!("{s}, case-1")))
        .collect();
    let [w, r] = [2, 3].map(|i| {
        case_1
            .iter()
            .map(|f| format!("{:.2}", f[i]))
            .collect::<Vec<_>>()
    });
    let claim = format!(
        "worst {} degrees (cylinder about z), {} (free cylinder), {} (box); rms {}, {}, {}",
        w[0], w[1], w[2], r[0], r[1], r[2]
    );
    assert!(
        kinematics.contains(&claim),
        "docs/kinematics.md should say: {claim}"
    );
    let most = |i: usize| case_1.iter().map(|f| f[i]).fold(0.0, f64::max);
    assert!(kinematics.contains(&format!("**position** within {:.2} mm", most(1))));
    assert!(kinematics.contains(&format!(
        "**re-solved joints** within {:.2} degree",
        most(4)
    )));
    // The error budget: exact readings, quantised, one LSB.
    let budget: Vec<Vec<f64>> = scenarios
        .iter()
        .map(|s| row_figures(&validation, s))
        .collect();
    let column = |i: usize| {
        budget
            .iter()
            .map(|f| format!("{:.2}", f[i]))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let claim = format!(
        "the 12-bit quantisation alone (no noise) costs {} degree; one LSB of noise brings it to {}",
        column(1),
        column(2)
    );
    assert!(
        kinematics.contains(&claim),
        "docs/kinematics.md should say: {claim}"
    );
    let exact = budget.iter().map(|f| f[0]).fold(0.0, f64::max);
    assert!(kinematics.contains(&format!(
        "stays within {:.2} degree",
        (exact * 100.0).ceil() / 100.0
    )));
}

/// docs/board.md's bit timing table is what the firmware computes from the
/// F446's APB1 clock.
#[test]
fn the_documented_bit_timings_are_the_boards() {
    use handctl_board::bit_timing::BitTiming;
    let doc = read("docs/board.md");
    let mut rows = 0;
    for (label, bitrate) in [
        ("125 kbit/s", 125_000),
        ("250 kbit/s", 250_000),
        ("500 kbit/s", 500_000),
        ("1 Mbit/s", 1_000_000),
    ] {
        let t = BitTiming::for_bitrate(45_000_000, bitrate).unwrap();
        let percent = f64::from(1 + t.segment1 as u32) / f64::from(t.quanta()) * 100.0;
        let row = format!(
            "| {label} | {} | 1 + {} + {} | {percent:.1} % |",
            t.prescaler, t.segment1, t.segment2
        );
        assert!(doc.contains(&row), "docs/board.md lacks {row}");
        rows += 1;
    }
    assert_eq!(rows, 4);
}

/// docs/protocol.md's table of the messages at node 1 is the catalogue's:
/// every kind's identifier and data ID, once.
#[test]
fn the_documented_identifiers_are_the_catalogues() {
    let doc = read("docs/protocol.md");
    let table = doc
        .split("### The messages at node 1")
        .nth(1)
        .expect("the identifier table");
    let hex = |cell: &str| {
        u16::from_str_radix(cell.trim().trim_matches('`').trim_start_matches("0x"), 16)
    };
    let documented: BTreeSet<(u16, u16)> = table
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|row| {
            let cells: Vec<&str> = row.split('|').collect();
            (hex(cells[1]).unwrap(), hex(cells[7]).unwrap())
        })
        .collect();
    let node = handctl_core::wire::NodeId::DEFAULT;
    let catalogue: BTreeSet<(u16, u16)> = MessageKind::ALL
        .iter()
        .map(|kind| (kind.can_id(node), kind.data_id(node)))
        .collect();
    assert_eq!(documented, catalogue);
}
