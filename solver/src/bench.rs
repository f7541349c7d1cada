//! Synthetic models for benchmarks and scale tests (built in code, so every run sees the same
//! model without shipping large files).

use crate::model::document::*;

fn bearing(name: &str, node: &str, to: Option<&str>) -> BearingSpec {
    BearingSpec {
        name: name.into(),
        node: node.into(),
        to: to.map(Into::into),
        kxx: Coef::Constant(5e7),
        kyy: Coef::Constant(7e7),
        kxy: Coef::Constant(1e7),
        kyx: Coef::Constant(-1e7),
        cxx: Coef::Constant(2e3),
        cyy: Coef::Constant(2.5e3),
        cxy: Coef::Constant(200.0),
        cyx: Coef::Constant(-200.0),
        ..Default::default()
    }
}

fn rotor(name: &str, stations: usize, length: f64, disks: &[(usize, f64)]) -> RotorSpec {
    let rows = (0..stations)
        .map(|i| {
            let z = length * i as f64 / (stations - 1) as f64;
            // A stepped shaft: thicker in the middle third, like a compressor's impeller hub.
            let od = if (stations / 3..2 * stations / 3).contains(&i) {
                0.12
            } else {
                0.09
            };
            let disk = disks.iter().find(|d| d.0 == i).map(|d| DiskBody {
                m: None,
                ip: None,
                id_inertia: None,
                od: Some(d.1),
                id: Some(od),
                width: Some(0.05),
                material: None,
            });
            StationSpec {
                z,
                name: Some(format!("s{i}")),
                od: (i + 1 < stations).then_some(od),
                id: 0.0,
                od_end: None,
                id_end: None,
                n: None,
                material: None,
                disk,
                mass: None,
            }
        })
        .collect();
    RotorSpec {
        name: name.into(),
        speed_ratio: 1.0,
        speed_offset: 0.0,
        material: Some("steel".into()),
        origin: [0.0; 3],
        axis: None,
        shear: true,
        rotary_inertia: true,
        gyroscopic: true,
        rayleigh: None,
        internal_damping: None,
        stations: rows,
        nodes: Vec::new(),
        elements: Vec::new(),
        disks: Vec::new(),
        masses: Vec::new(),
        internal_dampers: Vec::new(),
    }
}

/// The "compressor-size" rotor of the benchmark: 56 stations (336 DOF), three impeller disks,
/// two cross-coupled damped bearings (one also carries the axial and torsional support).
pub fn compressor() -> Document {
    let mut b1 = bearing("drive end", "s3", None);
    b1.kzz = Coef::Constant(1e8);
    b1.ktors = Coef::Constant(1e6);
    Document {
        format: FORMAT_TAG.into(),
        title: "Benchmark compressor rotor (56 stations)".into(),
        gravity: [0.0, -9.81, 0.0],
        materials: Default::default(),
        nodes: Vec::new(),
        rotors: vec![rotor(
            "compressor",
            56,
            1.4,
            &[(20, 0.36), (28, 0.36), (36, 0.34)],
        )],
        bearings: vec![b1, bearing("non-drive end", "s52", None)],
        stator: Default::default(),
        // One unbalance per impeller, 120° apart (the forced-response benchmark).
        unbalances: [("s20", 0.0), ("s28", 120.0), ("s36", 240.0)]
            .iter()
            .map(|&(at, phase_deg)| UnbalanceSpec {
                at: at.into(),
                mass: 1e-3,
                radius: 0.15,
                phase_deg,
            })
            .collect(),
        rubs: Vec::new(),
        squeeze_films: Vec::new(),
        cracks: Vec::new(),
        analysis: Default::default(),
    }
}

/// A rotor of `nodes / 2` stations inside a casing of `nodes / 2` frame-element nodes: the
/// bearings sit on the casing, whose ends are fixed — a rotor–stator model of `nodes` nodes.
pub fn rotor_in_casing(nodes: usize) -> Document {
    let half = (nodes / 2).max(8);
    let length = 3.0;
    let mut doc = compressor();
    doc.title = format!("Benchmark rotor in casing ({} nodes)", 2 * half);
    doc.rotors = vec![rotor(
        "rotor",
        half,
        length,
        &[(half / 3, 0.4), (half / 2, 0.4), (2 * half / 3, 0.38)],
    )];
    let (b1, b2) = (half / 20 + 1, half - half / 20 - 2);
    for i in 0..half {
        let z = length * i as f64 / (half - 1) as f64;
        doc.nodes.push(NodeSpec {
            name: format!("c{i}"),
            pos: [0.0, 0.0, z],
            fixed: if i == 0 || i == half - 1 {
                vec!["all".into()]
            } else {
                Vec::new()
            },
        });
    }
    doc.stator.material = Some("steel".into());
    doc.stator.frames = (0..half - 1)
        .map(|i| FrameSpec {
            from: format!("c{i}"),
            to: format!("c{}", i + 1),
            section: SectionSpec {
                od: Some(0.6),
                id: Some(0.56),
                ..Default::default()
            },
            orient: None,
            material: None,
        })
        .collect();
    let mut first = bearing("drive end", &format!("s{b1}"), Some(&format!("c{b1}")));
    first.kzz = Coef::Constant(1e8);
    first.ktors = Coef::Constant(1e6);
    doc.bearings = vec![
        first,
        bearing("non-drive end", &format!("s{b2}"), Some(&format!("c{b2}"))),
    ];
    // The compressor's unbalances sit on its impeller stations, which this rotor renumbers.
    doc.unbalances.clear();
    doc
}
