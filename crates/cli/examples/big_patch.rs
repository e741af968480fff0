//! A generated large patch, for the large-patch bench and the scaling test
//! (docs/performance.md, "Large patches"): `blocks` damped oscillators of
//! 10 elements each, written the way the shipped patchboards are (block
//! mappings, one element per entry, scale and provenance fields on every
//! element), each coupled to the one before through its summer. A 100k-element
//! patch is a few tens of megabytes, so it is generated, never committed.
//!
//! ```sh
//! cargo run --release -p anacomp-cli --example big_patch -- 10000 > /tmp/big.yaml   # 100,001 elements
//! anacomp --max-patch-size 64M check /tmp/big.yaml
//! ```

/// The patch text: a reference and `blocks` blocks of 10 elements (4 integrators,
/// an inverter, 4 pots, a summer), `1 + 10 × blocks` elements in all, with three
/// recorder channels. Linear and stable (each block is a damped oscillator
/// with a first-order lag), so it runs overload-free for any size.
pub fn big_patch(blocks: usize) -> String {
    let mut s = String::with_capacity(blocks * 2_400 + 1_000);
    s.push_str(
        "# A generated large patch: damped oscillators chained through their summers.\n\
         title: \"generated large patch\"\n\
         source: \"crates/cli/examples/big_patch.rs\"\n\
         machine:\n  preset: er1193\n\
         elements:\n\
         \x20 - id: R\n    kind: reference\n    value: 1\n    definition: \"+1 MU reference\"\n",
    );
    for b in 0..blocks {
        let prev = if b == 0 {
            "R".to_string()
        } else {
            format!("S{}", b - 1)
        };
        let n = 4 * b;
        s.push_str(&format!(
            "  # ---------------- block {b} ----------------\n\
             \x20 - id: V{b}\n    kind: integrator\n    inputs:\n      - {{ from: PD{b}, gain: 1 }}\n      - {{ from: PK{b}, gain: 4 }}\n      - {{ from: S{b}, gain: 1 }}\n    ic: 0\n    variable: v{b}\n    max: 2.0\n    units: \"m/s\"\n    definition: \"−v/v_m of block {b}\"\n    equation: \"m v̇ = −c v − k x + u\"\n\
             \x20 - id: X{b}\n    kind: integrator\n    inputs:\n      - {{ from: PX{b}, gain: 4 }}\n    ic: 0.1\n    variable: x{b}\n    max: 1.0\n    units: \"m\"\n    definition: \"+x/x_m of block {b}\"\n    equation: \"ẋ = v\"\n\
             \x20 - id: N{b}\n    kind: inverter\n    inputs: [{{ from: V{b} }}]\n    variable: v{b}\n    max: 2.0\n    units: \"m/s\"\n    definition: \"+v/v_m of block {b}\"\n\
             \x20 - id: PD{b}\n    kind: pot\n    number: {}\n    input: V{b}\n    setting: 0.3\n    definition: \"c/m\"\n\
             \x20 - id: PK{b}\n    kind: pot\n    number: {}\n    input: X{b}\n    setting: 0.5\n    definition: \"k/(4 m)\"\n\
             \x20 - id: PX{b}\n    kind: pot\n    number: {}\n    input: N{b}\n    setting: 0.5\n    definition: \"v_m/(4 x_m)\"\n\
             \x20 - id: PC{b}\n    kind: pot\n    number: {}\n    input: {prev}\n    setting: 0.05\n    definition: \"coupling to the block before\"\n\
             \x20 - id: S{b}\n    kind: summer\n    inputs:\n      - {{ from: PC{b}, gain: 1 }}\n      - {{ from: X{b}, gain: 1 }}\n    max: 2.0\n    units: \"N\"\n    definition: \"−(coupling + x) of block {b}\"\n\
             \x20 - id: L{b}\n    kind: integrator\n    inputs:\n      - {{ from: S{b}, gain: 1 }}\n      - {{ from: L{b}, gain: 1 }}\n    ic: 0\n    max: 2.0\n    units: \"N\"\n    definition: \"a first-order lag of the summer, block {b}\"\n\
             \x20 - id: M{b}\n    kind: integrator\n    inputs:\n      - {{ from: N{b}, gain: 1 }}\n      - {{ from: M{b}, gain: 1 }}\n    ic: 0\n    max: 2.0\n    units: \"m\"\n    definition: \"a lag of the velocity, block {b}\"\n",
            n + 1,
            n + 2,
            n + 3,
            n + 4,
        ));
    }
    let last = blocks.saturating_sub(1);
    s.push_str(&format!(
        "recorder:\n  channels:\n    - {{ signal: X0, label: \"x0\", per_division: 0.2 }}\n    - {{ signal: S{mid}, label: \"S mid\", per_division: 0.2 }}\n    - {{ signal: X{last}, label: \"x last\", per_division: 0.2 }}\n\
         run:\n  method: rk4\n  dt: 0.01\n  sample: 0.1\n  modes:\n    - {{ mode: ic, duration: 0 }}\n    - {{ mode: op, duration: 1 }}\n",
        mid = blocks / 2,
    ));
    s
}

#[allow(dead_code)]
fn main() {
    let blocks: usize = match std::env::args().nth(1).map(|a| a.parse()) {
        Some(Ok(b)) => b,
        _ => {
            eprintln!(
                "usage: big_patch BLOCKS   (writes a patch of 1 + 10 × BLOCKS elements to stdout)"
            );
            std::process::exit(2);
        }
    };
    print!("{}", big_patch(blocks));
}
