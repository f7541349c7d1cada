//! The model editor: the `whirl/1` document as editable tables and forms, units shown, the
//! build error shown next to the field it names.
//!
//! Every widget edits the [`Document`] in place; the app compares it with the previous frame's
//! copy to record undo steps and start a new solve.

use egui::{Color32, DragValue, RichText, Ui};
use whirl_solver::model::document::{
    BearingSpec, Coef, CrackSpec, DiskBody, MaterialSpec, RotorSpec, RubSpec, SqueezeFilmSpec,
    StationSpec, UnbalanceSpec,
};
use whirl_solver::model::{Document, ModelError};
use whirl_solver::units::SpeedUnit;

/// The editor's view of the last build error.
pub struct Editor<'a> {
    /// The error of the last build, if any.
    pub error: Option<&'a ModelError>,
    /// The unit speeds are shown in (bearing tables).
    pub unit: SpeedUnit,
}

impl Editor<'_> {
    fn error_at(&self, path: &str) -> Option<&str> {
        self.error
            .filter(|e| e.path.to_string() == path)
            .map(|e| e.message.as_str())
    }

    fn error_under(&self, prefix: &str) -> Option<&ModelError> {
        self.error.filter(|e| {
            let p = e.path.to_string();
            p == prefix
                || p.starts_with(&format!("{prefix}."))
                || p.starts_with(&format!("{prefix}["))
        })
    }

    /// A number with its unit; red with the message when the build error names it.
    fn number(
        &self,
        ui: &mut Ui,
        v: &mut f64,
        unit: &str,
        path: &str,
        label: &str,
    ) -> egui::Response {
        let bad = self.error_at(path);
        let speed = (v.abs() * 0.005).max(1e-6);
        let shown = *v;
        // A NaN or infinity read from a file stays as it is until the user types a number:
        // egui's drag value would turn a NaN into infinity just by showing it.
        let mut x = shown;
        let w = keep_digits(DragValue::new(&mut x), shown)
            .speed(speed)
            .suffix(format!(" {unit}"));
        let r = ui.add(w);
        if x.is_finite() || shown.is_finite() {
            *v = x;
        }
        let r = r.on_hover_text(format!("{label} ({path}) = {} {unit}", fmt_num(*v)));
        if let Some(msg) = bad {
            ui.painter().rect_stroke(
                r.rect.expand(1.0),
                2.0,
                egui::Stroke::new(1.5, Color32::RED),
                egui::StrokeKind::Outside,
            );
            ui.colored_label(Color32::RED, msg);
        }
        r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::SpinButton, true, label));
        r
    }

    /// An optional number, shown as `default` while it is not given; it is written into the
    /// document only when the user changes it (showing a model must not change it), or, where
    /// the model needs it (an error at its path), when the user leaves the field: the value
    /// shown is then the one taken, even if it is the default.
    fn optional(
        &self,
        ui: &mut Ui,
        v: &mut Option<f64>,
        default: f64,
        unit: &str,
        path: &str,
        label: &str,
    ) {
        let mut x = v.unwrap_or(default);
        let r = self.number(ui, &mut x, unit, path, label);
        let needed = v.is_none() && self.error_at(path).is_some();
        if v.is_some() || x != default || (needed && (r.lost_focus() || r.drag_stopped())) {
            *v = Some(x);
        }
    }

    fn text(&self, ui: &mut Ui, v: &mut String, path: &str, label: &str) {
        let r = ui.add(egui::TextEdit::singleline(v).desired_width(90.0));
        r.widget_info(|| egui::WidgetInfo::labeled(egui::Role::TextInput, true, label));
        if let Some(msg) = self.error_at(path) {
            ui.colored_label(Color32::RED, msg);
        }
    }

    /// The whole editor.
    pub fn show(&self, ui: &mut Ui, doc: &mut Document) {
        if let Some(e) = self.error {
            ui.colored_label(Color32::RED, format!("Model error: {e}"));
            ui.label(RichText::new("The last good solution stays on screen.").small());
            ui.separator();
        }
        ui.horizontal(|ui| {
            ui.label("Title");
            crate::app::named(
                ui.text_edit_singleline(&mut doc.title),
                egui::Role::TextInput,
                "title",
            );
        });
        egui::CollapsingHeader::new("Rotors")
            .default_open(true)
            .show(ui, |ui| self.rotors(ui, &mut doc.rotors));
        egui::CollapsingHeader::new(format!("Bearings ({})", doc.bearings.len()))
            .default_open(true)
            .show(ui, |ui| self.bearings(ui, &mut doc.bearings));
        egui::CollapsingHeader::new(format!("Unbalances ({})", doc.unbalances.len()))
            .show(ui, |ui| self.unbalances(ui, &mut doc.unbalances));
        egui::CollapsingHeader::new(format!("Materials ({})", doc.materials.len()))
            .show(ui, |ui| self.materials(ui, doc));
        egui::CollapsingHeader::new("Stator").show(ui, |ui| self.stator(ui, doc));
        let count = doc.rubs.len() + doc.squeeze_films.len() + doc.cracks.len();
        egui::CollapsingHeader::new(format!("Nonlinear elements ({count})"))
            .show(ui, |ui| self.nonlinear(ui, doc));
    }

    /// Rubs, squeeze-film dampers and cracks (transient and harmonic balance only).
    fn nonlinear(&self, ui: &mut Ui, doc: &mut Document) {
        ui.label(
            RichText::new(
                "Seen by the run-up and harmonic balance; modes and Campbell see the linear model.",
            )
            .small(),
        );
        ui.label(RichText::new("Rubs").strong());
        let mut remove = None;
        egui::Grid::new("rubs").striped(true).show(ui, |ui| {
            for h in ["node", "clearance", "stiffness", "μ", "radius", ""] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (i, r) in doc.rubs.iter_mut().enumerate() {
                let p = format!("rubs[{i}]");
                self.text(
                    ui,
                    &mut r.node,
                    &format!("{p}.node"),
                    &format!("rub {i} node"),
                );
                let fields: [(&mut f64, &str, &str); 4] = [
                    (&mut r.clearance, "m", "clearance"),
                    (&mut r.stiffness, "N/m", "stiffness"),
                    (&mut r.friction, "", "friction"),
                    (&mut r.radius, "m", "radius"),
                ];
                for (v, unit, name) in fields {
                    self.number(
                        ui,
                        v,
                        unit,
                        &format!("{p}.{name}"),
                        &format!("rub {i} {name}"),
                    );
                }
                if ui.small_button("del").clicked() {
                    remove = Some(i);
                }
                ui.end_row();
            }
        });
        if let Some(i) = remove {
            doc.rubs.remove(i);
        }
        let first_node = || {
            doc.unbalances
                .first()
                .map(|u| u.at.clone())
                .unwrap_or_default()
        };
        if ui.button("+ rub").clicked() {
            let node = first_node();
            doc.rubs.push(RubSpec {
                name: format!("rub{}", doc.rubs.len() + 1),
                node,
                to: None,
                clearance: 1e-4,
                stiffness: 1e7,
                friction: 0.1,
                radius: 0.05,
            });
        }
        ui.label(RichText::new("Squeeze-film dampers").strong());
        let mut remove = None;
        egui::Grid::new("squeeze films")
            .striped(true)
            .show(ui, |ui| {
                for h in ["node", "radius", "length", "clearance", "viscosity", ""] {
                    ui.label(RichText::new(h).strong());
                }
                ui.end_row();
                for (i, f) in doc.squeeze_films.iter_mut().enumerate() {
                    let p = format!("squeeze_films[{i}]");
                    let label = format!("squeeze film {i} node");
                    self.text(ui, &mut f.node, &format!("{p}.node"), &label);
                    let fields: [(&mut f64, &str, &str); 4] = [
                        (&mut f.radius, "m", "radius"),
                        (&mut f.length, "m", "length"),
                        (&mut f.clearance, "m", "clearance"),
                        (&mut f.viscosity, "Pa·s", "viscosity"),
                    ];
                    for (v, unit, name) in fields {
                        let label = format!("squeeze film {i} {name}");
                        self.number(ui, v, unit, &format!("{p}.{name}"), &label);
                    }
                    if ui.small_button("del").clicked() {
                        remove = Some(i);
                    }
                    ui.end_row();
                }
            });
        if let Some(i) = remove {
            doc.squeeze_films.remove(i);
        }
        if ui.button("+ squeeze film").clicked() {
            let node = first_node();
            doc.squeeze_films.push(SqueezeFilmSpec {
                name: format!("sfd{}", doc.squeeze_films.len() + 1),
                node,
                to: None,
                radius: 0.05,
                length: 0.02,
                clearance: 2e-4,
                viscosity: 0.01,
            });
        }
        ui.label(RichText::new("Breathing cracks").strong());
        let mut remove = None;
        egui::Grid::new("cracks").striped(true).show(ui, |ui| {
            for h in ["element at", "loss", "angle", "breathing", ""] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (i, c) in doc.cracks.iter_mut().enumerate() {
                let p = format!("cracks[{i}]");
                self.text(
                    ui,
                    &mut c.at,
                    &format!("{p}.at"),
                    &format!("crack {i} node"),
                );
                self.number(
                    ui,
                    &mut c.loss,
                    "",
                    &format!("{p}.loss"),
                    &format!("crack {i} loss"),
                );
                let label = format!("crack {i} angle");
                self.number(ui, &mut c.angle_deg, "°", &format!("{p}.angle_deg"), &label);
                crate::app::named(
                    ui.checkbox(&mut c.breathing, ""),
                    egui::Role::CheckBox,
                    &format!("crack {i} breathing"),
                );
                if ui.small_button("del").clicked() {
                    remove = Some(i);
                }
                ui.end_row();
            }
        });
        if let Some(i) = remove {
            doc.cracks.remove(i);
        }
        if ui.button("+ crack").clicked() {
            let at = doc
                .rotors
                .first()
                .and_then(|r| r.stations.get(r.stations.len() / 2))
                .and_then(|s| s.name.clone())
                .unwrap_or_default();
            doc.cracks.push(CrackSpec {
                name: format!("crack{}", doc.cracks.len() + 1),
                at,
                loss: 0.2,
                angle_deg: 0.0,
                opens_toward: None,
                breathing: true,
            });
        }
    }

    fn rotors(&self, ui: &mut Ui, rotors: &mut Vec<RotorSpec>) {
        let mut remove = None;
        let mut duplicate = None;
        for (r, rotor) in rotors.iter_mut().enumerate() {
            let base = format!("rotors[{r}]");
            egui::CollapsingHeader::new(format!(
                "{} ({} stations)",
                rotor.name,
                rotor.stations.len()
            ))
            .id_salt(("rotor", r))
            .default_open(r == 0)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.label("Name");
                    self.text(ui, &mut rotor.name, &format!("{base}.name"), "rotor name");
                });
                ui.horizontal(|ui| {
                    ui.label("Speed ratio");
                    self.number(
                        ui,
                        &mut rotor.speed_ratio,
                        "",
                        &format!("{base}.speed_ratio"),
                        "speed ratio",
                    );
                    ui.checkbox(&mut rotor.gyroscopic, "gyroscopic");
                    ui.checkbox(&mut rotor.shear, "shear");
                });
                if rotor.stations.is_empty() {
                    ui.label(format!(
                        "Explicit form: {} nodes, {} elements (edit in the file).",
                        rotor.nodes.len(),
                        rotor.elements.len()
                    ));
                } else {
                    self.stations(ui, &base, &rotor.name, &mut rotor.stations);
                }
                ui.horizontal(|ui| {
                    // An explicit-form rotor's nodes are the model's own: a copy would share
                    // them, so it is copied in the file, not here.
                    let explicit = rotor.stations.is_empty();
                    if ui
                        .add_enabled(!explicit, egui::Button::new("Duplicate rotor"))
                        .on_disabled_hover_text("An explicit-form rotor is copied in the file.")
                        .clicked()
                    {
                        duplicate = Some(r);
                    }
                    if ui.button("Remove rotor").clicked() {
                        remove = Some(r);
                    }
                });
            });
        }
        if let Some(r) = duplicate {
            // Rotor and station names are the model's node names: the copy's are new ones.
            let mut copy = rotors[r].clone();
            copy.name = fresh_name(&rotors[r].name, |n| rotors.iter().any(|x| x.name == n));
            let mut names: Vec<String> = rotors
                .iter()
                .flat_map(|x| x.stations.iter().filter_map(|s| s.name.clone()))
                .collect();
            for st in &mut copy.stations {
                if let Some(n) = &st.name {
                    let fresh = fresh_name(n, |m| names.iter().any(|x| x == m));
                    names.push(fresh.clone());
                    st.name = Some(fresh);
                }
            }
            rotors.insert(r + 1, copy);
        }
        if let Some(r) = remove {
            rotors.remove(r);
        }
    }

    fn stations(&self, ui: &mut Ui, base: &str, rotor: &str, stations: &mut Vec<StationSpec>) {
        let mut remove = None;
        let mut duplicate = None;
        let last = stations.len().saturating_sub(1);
        egui::Grid::new(("stations", base))
            .striped(true)
            .show(ui, |ui| {
                for h in ["edit", "#", "z", "OD", "ID", "n", "disk"] {
                    ui.label(RichText::new(h).strong());
                }
                ui.end_row();
                for (i, s) in stations.iter_mut().enumerate() {
                    let p = format!("{base}.stations[{i}]");
                    ui.horizontal(|ui| {
                        if ui
                            .small_button("dup")
                            .on_hover_text("Duplicate station")
                            .clicked()
                        {
                            duplicate = Some(i);
                        }
                        // A rotor keeps two stations: one element.
                        if ui
                            .add_enabled(last > 1, egui::Button::new("del").small())
                            .on_hover_text("Remove station")
                            .on_disabled_hover_text("A rotor needs at least two stations")
                            .clicked()
                        {
                            remove = Some(i);
                        }
                    });
                    ui.label(s.name.clone().unwrap_or_else(|| i.to_string()));
                    self.number(
                        ui,
                        &mut s.z,
                        "m",
                        &format!("{p}.z"),
                        &format!("station {i} z"),
                    );
                    if i < last {
                        self.optional(
                            ui,
                            &mut s.od,
                            0.05,
                            "m",
                            &format!("{p}.od"),
                            &format!("station {i} OD"),
                        );
                        self.number(
                            ui,
                            &mut s.id,
                            "m",
                            &format!("{p}.id"),
                            &format!("station {i} ID"),
                        );
                        let mut n = s.n.unwrap_or(1);
                        crate::app::named(
                            ui.add(DragValue::new(&mut n).range(1..=200).speed(0.1)),
                            egui::Role::SpinButton,
                            &format!("station {i} elements"),
                        );
                        if n != s.n.unwrap_or(1) {
                            s.n = Some(n);
                        }
                    } else {
                        for _ in 0..3 {
                            ui.label("—");
                        }
                    }
                    if s.disk.is_some() {
                        if ui
                            .small_button("−")
                            .on_hover_text("Remove the disk")
                            .clicked()
                        {
                            s.disk = None;
                        }
                    } else if ui
                        .small_button("+")
                        .on_hover_text("Add a disk here")
                        .clicked()
                    {
                        s.disk = Some(DiskBody {
                            m: Some(10.0),
                            ip: Some(0.1),
                            id_inertia: Some(0.05),
                            od: None,
                            id: None,
                            width: None,
                            material: None,
                        });
                    }
                    ui.end_row();
                    // An error on a field this row has no widget for (n, the disk, ...).
                    if let Some(e) = self.error_under(&p)
                        && !["z", "od", "id"]
                            .iter()
                            .any(|f| e.path.to_string() == format!("{p}.{f}"))
                        && !e.path.to_string().starts_with(&format!("{p}.disk"))
                    {
                        ui.colored_label(Color32::RED, e.to_string());
                        ui.end_row();
                    }
                }
            });
        // A station without a name is called "<rotor>.<index>", and bearings and unbalances
        // may name it so: before the indices shift, every station takes its name for good.
        if duplicate.is_some() || remove.is_some() {
            for (i, s) in stations.iter_mut().enumerate() {
                if s.name.is_none() {
                    s.name = Some(format!("{rotor}.{i}"));
                }
            }
        }
        if let Some(i) = duplicate {
            let mut copy = stations[i].clone();
            copy.name = Some(unused_name(stations, rotor, &stations[i]));
            let next_z = stations.get(i + 1).map(|n| n.z);
            // A copy of the last station becomes the last; the station it copies now starts
            // an element to it, which needs a section: the one of the element before it.
            if next_z.is_none() && stations[i].od.is_none() {
                let before = i.checked_sub(1).map(|p| stations[p].clone());
                let s = &mut stations[i];
                s.od = Some(
                    before
                        .as_ref()
                        .and_then(|p| p.od_end.or(p.od))
                        .unwrap_or(0.05),
                );
                s.id = before.as_ref().map_or(0.0, |p| p.id_end.unwrap_or(p.id));
                s.material = before.and_then(|p| p.material);
            }
            copy.z = match next_z {
                Some(z) => 0.5 * (copy.z + z),
                None => copy.z + 0.1,
            };
            copy.disk = None;
            stations.insert(i + 1, copy);
        }
        if let Some(i) = remove {
            stations.remove(i);
            // The new last station starts no element: drop what described the one after it.
            if i == stations.len()
                && let Some(last) = stations.last_mut()
            {
                last.od = None;
                last.id = 0.0;
                last.od_end = None;
                last.id_end = None;
                last.n = None;
                last.material = None;
            }
        }
        if ui.button("+ station").clicked() {
            let z = stations.last().map_or(0.0, |s| s.z + 0.1);
            if let Some(last) = stations.last_mut()
                && last.od.is_none()
            {
                last.od = Some(0.05);
            }
            stations.push(StationSpec {
                z,
                name: None,
                od: None,
                id: 0.0,
                od_end: None,
                id_end: None,
                n: None,
                material: None,
                disk: None,
                mass: None,
            });
        }
        // Disks on the stations, each with its mass properties (or its geometry).
        let with_disks: Vec<usize> = (0..stations.len())
            .filter(|&i| stations[i].disk.is_some())
            .collect();
        if !with_disks.is_empty() {
            ui.label(RichText::new("Disks").strong());
            egui::Grid::new(("disks", base))
                .striped(true)
                .show(ui, |ui| {
                    for h in ["at", "form", "", "", ""] {
                        ui.label(RichText::new(h).strong());
                    }
                    ui.end_row();
                    for i in with_disks {
                        let s = &mut stations[i];
                        let p = format!("{base}.stations[{i}].disk");
                        ui.label(s.name.clone().unwrap_or_else(|| i.to_string()));
                        let Some(d) = s.disk.as_mut() else { continue };
                        type Field<'a> = (&'a str, &'a mut Option<f64>, &'a str, &'a str, f64);
                        let fields: [Field; 3] = if d.m.is_some() {
                            ui.label("mass");
                            [
                                ("m", &mut d.m, "kg", "mass", 0.0),
                                ("Ip", &mut d.ip, "kg·m²", "Ip", 0.0),
                                ("Id", &mut d.id_inertia, "kg·m²", "Id", 0.0),
                            ]
                        } else {
                            ui.label("geometry");
                            [
                                ("od", &mut d.od, "m", "OD", 0.2),
                                ("width", &mut d.width, "m", "width", 0.05),
                                ("id", &mut d.id, "m", "bore", 0.0),
                            ]
                        };
                        for (key, v, unit, name, default) in fields {
                            ui.horizontal(|ui| {
                                ui.label(name);
                                let path = format!("{p}.{key}");
                                self.optional(
                                    ui,
                                    v,
                                    default,
                                    unit,
                                    &path,
                                    &format!("station {i} disk {name}"),
                                );
                            });
                        }
                        ui.end_row();
                    }
                });
        }
    }

    fn coef(&self, ui: &mut Ui, c: &mut Coef, unit: &str, path: &str, label: &str) {
        match c {
            Coef::Constant(v) => {
                self.number(ui, v, unit, path, label);
            }
            Coef::Table(vs) => {
                ui.vertical(|ui| {
                    for (k, v) in vs.iter_mut().enumerate() {
                        self.number(
                            ui,
                            v,
                            unit,
                            &format!("{path}[{k}]"),
                            &format!("{label} row {k}"),
                        );
                    }
                });
                if let Some(msg) = self.error_at(path) {
                    ui.colored_label(Color32::RED, msg);
                }
            }
        }
    }

    fn bearings(&self, ui: &mut Ui, bearings: &mut Vec<BearingSpec>) {
        let mut remove = None;
        let mut duplicate = None;
        for (b, br) in bearings.iter_mut().enumerate() {
            let p = format!("bearings[{b}]");
            egui::CollapsingHeader::new(format!("{} @ {}", br.name, br.node))
                .id_salt(("bearing", b))
                .default_open(b < 2)
                .show(ui, |ui| {
                    if let Some(e) = self.error_under(&p) {
                        ui.colored_label(Color32::RED, e.to_string());
                    }
                    egui::Grid::new(("bearing grid", b)).show(ui, |ui| {
                        ui.label("Name");
                        self.text(
                            ui,
                            &mut br.name,
                            &format!("{p}.name"),
                            &format!("bearing {b} name"),
                        );
                        ui.end_row();
                        ui.label("Node");
                        self.text(
                            ui,
                            &mut br.node,
                            &format!("{p}.node"),
                            &format!("bearing {b} node"),
                        );
                        ui.end_row();
                        if !br.speeds.is_empty() {
                            ui.label("Table speeds");
                            ui.label(
                                br.speeds
                                    .iter()
                                    .map(|s| fmt_num(self.unit.from_rad_s(*s)))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                                    + &format!(" {}", self.unit),
                            );
                            ui.end_row();
                        }
                        let fields: [(&str, &mut Coef, &str); 8] = [
                            ("kxx", &mut br.kxx, "N/m"),
                            ("kxy", &mut br.kxy, "N/m"),
                            ("kyx", &mut br.kyx, "N/m"),
                            ("kyy", &mut br.kyy, "N/m"),
                            ("cxx", &mut br.cxx, "N·s/m"),
                            ("cxy", &mut br.cxy, "N·s/m"),
                            ("cyx", &mut br.cyx, "N·s/m"),
                            ("cyy", &mut br.cyy, "N·s/m"),
                        ];
                        for (name, c, unit) in fields {
                            ui.label(name);
                            self.coef(
                                ui,
                                c,
                                unit,
                                &format!("{p}.{name}"),
                                &format!("bearing {b} {name}"),
                            );
                            ui.end_row();
                        }
                        // The nonlinear spring on top of K (run-up and harmonic balance).
                        let mut cubic = br.cubic.is_some();
                        if ui.checkbox(&mut cubic, "cubic k₃").changed() {
                            br.cubic = cubic.then_some([0.0, 0.0]);
                        }
                        match &mut br.cubic {
                            Some(k3) => {
                                ui.horizontal(|ui| {
                                    for (k, v) in k3.iter_mut().enumerate() {
                                        let dir = ["a", "b"][k];
                                        self.number(
                                            ui,
                                            v,
                                            "N/m³",
                                            &format!("{p}.cubic[{k}]"),
                                            &format!("bearing {b} cubic {dir}"),
                                        );
                                    }
                                });
                            }
                            None => {
                                ui.label("");
                            }
                        }
                        ui.end_row();
                        if let Some(t) = &br.force_table {
                            ui.label("force table");
                            ui.label(format!(
                                "{} points to {} m (edit in the file)",
                                t.deflection.len(),
                                t.deflection.last().map_or(String::new(), |d| fmt_num(*d))
                            ));
                            ui.end_row();
                        }
                    });
                    ui.horizontal(|ui| {
                        if ui.button("Duplicate").clicked() {
                            duplicate = Some(b);
                        }
                        if ui.button("Remove").clicked() {
                            remove = Some(b);
                        }
                    });
                });
        }
        if let Some(b) = duplicate {
            let mut copy = bearings[b].clone();
            copy.name = format!("{}_copy", copy.name);
            bearings.insert(b + 1, copy);
        }
        if let Some(b) = remove {
            bearings.remove(b);
        }
        if ui.button("+ bearing").clicked() {
            bearings.push(BearingSpec {
                name: format!("B{}", bearings.len() + 1),
                node: bearings.last().map(|b| b.node.clone()).unwrap_or_default(),
                kxx: Coef::Constant(1e7),
                kyy: Coef::Constant(1e7),
                ..BearingSpec::default()
            });
        }
    }

    fn unbalances(&self, ui: &mut Ui, list: &mut Vec<UnbalanceSpec>) {
        let mut remove = None;
        egui::Grid::new("unbalances").striped(true).show(ui, |ui| {
            for h in ["at", "mass", "radius", "phase", ""] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (i, u) in list.iter_mut().enumerate() {
                let p = format!("unbalances[{i}]");
                self.text(
                    ui,
                    &mut u.at,
                    &format!("{p}.at"),
                    &format!("unbalance {i} node"),
                );
                self.number(
                    ui,
                    &mut u.mass,
                    "kg",
                    &format!("{p}.mass"),
                    &format!("unbalance {i} mass"),
                );
                self.number(
                    ui,
                    &mut u.radius,
                    "m",
                    &format!("{p}.radius"),
                    &format!("unbalance {i} radius"),
                );
                self.number(
                    ui,
                    &mut u.phase_deg,
                    "°",
                    &format!("{p}.phase_deg"),
                    &format!("unbalance {i} phase"),
                );
                if ui.small_button("del").clicked() {
                    remove = Some(i);
                }
                ui.end_row();
            }
        });
        if let Some(i) = remove {
            list.remove(i);
        }
        if ui.button("+ unbalance").clicked() {
            let at = list.last().map(|u| u.at.clone()).unwrap_or_default();
            list.push(UnbalanceSpec {
                at,
                mass: 1e-3,
                radius: 0.05,
                phase_deg: 0.0,
            });
        }
    }

    fn materials(&self, ui: &mut Ui, doc: &mut Document) {
        ui.label(RichText::new("Built in: steel, aluminium, titanium.").small());
        let mut remove = None;
        egui::Grid::new("materials").striped(true).show(ui, |ui| {
            for h in ["name", "E", "ν or G", "ρ", ""] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (name, m) in doc.materials.iter_mut() {
                let p = format!("materials.{name}");
                ui.label(name);
                self.number(ui, &mut m.e, "Pa", &format!("{p}.E"), &format!("{name} E"));
                // A material gives ν or G, never both: the one it gives is the one edited.
                match &mut m.g {
                    Some(g) => {
                        self.number(ui, g, "Pa", &format!("{p}.G"), &format!("{name} G"));
                    }
                    None => self.optional(
                        ui,
                        &mut m.nu,
                        0.3,
                        "",
                        &format!("{p}.nu"),
                        &format!("{name} nu"),
                    ),
                }
                self.number(
                    ui,
                    &mut m.rho,
                    "kg/m³",
                    &format!("{p}.rho"),
                    &format!("{name} rho"),
                );
                if ui.small_button("del").clicked() {
                    remove = Some(name.clone());
                }
                ui.end_row();
            }
        });
        if let Some(n) = remove {
            doc.materials.remove(&n);
        }
        if ui.button("+ material").clicked() {
            let name = format!("material{}", doc.materials.len() + 1);
            doc.materials.insert(
                name,
                MaterialSpec {
                    e: 2.0e11,
                    g: None,
                    nu: Some(0.3),
                    rho: 7800.0,
                },
            );
        }
    }

    fn stator(&self, ui: &mut Ui, doc: &mut Document) {
        let s = &mut doc.stator;
        ui.label(format!(
            "{} nodes, {} frame elements, {} rigid links (edit in the file).",
            doc.nodes.len(),
            s.frames.len(),
            s.rigid_links.len()
        ));
        egui::Grid::new("springs").striped(true).show(ui, |ui| {
            for h in ["spring", "kx", "ky", "kz"] {
                ui.label(RichText::new(h).strong());
            }
            ui.end_row();
            for (i, sp) in s.springs.iter_mut().enumerate() {
                let p = format!("stator.springs[{i}]");
                ui.label(format!(
                    "{} → {}",
                    sp.from,
                    sp.to.as_deref().unwrap_or("ground")
                ));
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    self.number(
                        ui,
                        &mut sp.k[k],
                        "N/m",
                        &format!("{p}.k[{k}]"),
                        &format!("spring {i} k{axis}"),
                    );
                }
                ui.end_row();
            }
        });
        for (i, m) in s.masses.iter_mut().enumerate() {
            ui.horizontal(|ui| {
                ui.label(format!("mass at {}", m.at));
                self.number(
                    ui,
                    &mut m.m,
                    "kg",
                    &format!("stator.masses[{i}].m"),
                    &format!("stator mass {i}"),
                );
            });
        }
    }
}

/// A drag value shown with [`fmt_num`]'s four figures that keeps every digit of `shown` (its
/// value this frame) when its text is taken back unchanged on leaving the field; text that is
/// not a finite number is refused, and the value stays.
pub fn keep_digits(w: DragValue<'_>, shown: f64) -> DragValue<'_> {
    let parse = move |t: &str| {
        let t: String = t
            .chars()
            .filter(|c| !c.is_whitespace())
            .map(|c| if c == '−' { '-' } else { c })
            .collect();
        if t == fmt_num(shown) {
            return Some(shown);
        }
        t.parse::<f64>().ok().filter(|x| x.is_finite())
    };
    w.custom_formatter(|x, _| fmt_num(x)).custom_parser(parse)
}

/// A station name no station of the rotor has: the copied station's name with a suffix.
fn unused_name(stations: &[StationSpec], rotor: &str, of: &StationSpec) -> String {
    let stem = of.name.clone().unwrap_or_else(|| rotor.to_owned());
    fresh_name(&stem, |n| {
        stations.iter().any(|s| s.name.as_deref() == Some(n))
    })
}

/// `stem` with the first suffix `_1`, `_2`, … that `taken` does not hold.
fn fresh_name(stem: &str, taken: impl Fn(&str) -> bool) -> String {
    (1..)
        .map(|k| format!("{stem}_{k}"))
        .find(|n| !taken(n))
        .unwrap_or_else(|| stem.to_owned())
}

/// A number as an engineer reads it: 4 significant figures, exponent when large or small.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.4e}")
    } else {
        let s = format!("{v:.4}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    }
}
