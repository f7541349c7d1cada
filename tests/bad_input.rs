//! Bad input gets a clear error naming the file, line and column of the field at fault — one
//! test per kind of mistake, none of which may panic.

use whirl_solver::model::{LoadError, load_str};

/// A small valid model; each test breaks one thing in it.
const GOOD: &str = r#"format = "whirl/1"
[[rotors]]
name = "r"
material = "steel"
stations = [
  { z = 0.0, name = "A", od = 0.05 },
  { z = 0.5, name = "B", od = 0.05, disk = { od = 0.3, id = 0.05, width = 0.05 } },
  { z = 1.0, name = "C" },
]
[[bearings]]
name = "b1"
node = "A"
kxx = 1e6
kyy = 1e6
[[bearings]]
name = "b2"
node = "C"
kxx = 1e6
kyy = 1e6
"#;

fn fails(text: &str) -> LoadError {
    match load_str(text, "bad.toml") {
        Ok(_) => panic!("accepted a bad model:\n{text}"),
        Err(e) => e,
    }
}

/// The error names `bad.toml`, the expected line, and says `what`.
fn expect(text: &str, line: usize, what: &str) {
    let e = fails(text);
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!("bad.toml:{line}:")),
        "wrong place: {shown}"
    );
    assert!(e.column.is_some(), "no column: {shown}");
    assert!(shown.contains(what), "message should say '{what}': {shown}");
}

#[test]
fn the_good_model_loads() {
    load_str(GOOD, "good.toml").unwrap();
}

#[test]
fn unknown_node_reference() {
    expect(
        &GOOD.replace("node = \"C\"", "node = \"Z\""),
        17,
        "unknown node \"Z\"",
    );
}

#[test]
fn unknown_material_reference() {
    expect(
        &GOOD.replace("material = \"steel\"", "material = \"unobtainium\""),
        4,
        "unknown material \"unobtainium\"",
    );
}

#[test]
fn non_positive_length() {
    expect(&GOOD.replace("z = 0.5", "z = 0.0"), 7, "increasing z");
    let explicit = r#"format = "whirl/1"
[[nodes]]
name = "a"
pos = [0.0, 0.0, 0.0]
[[nodes]]
name = "b"
pos = [0.0, 0.0, 0.0]
[[rotors]]
name = "r"
axis = [0.0, 0.0, 1.0]
nodes = ["a", "b"]
elements = [{ from = "a", to = "b", od = 0.05, material = "steel" }]
"#;
    expect(explicit, 12, "zero length");
}

#[test]
fn non_positive_diameter() {
    expect(
        &GOOD.replace(
            "{ z = 0.0, name = \"A\", od = 0.05 }",
            "{ z = 0.0, name = \"A\", od = -0.05 }",
        ),
        6,
        "must be positive (got -0.05)",
    );
    expect(
        &GOOD.replace("width = 0.05", "width = 0.0"),
        7,
        "must be positive",
    );
}

#[test]
fn non_positive_density() {
    let text = GOOD.replace("material = \"steel\"", "material = \"foam\"")
        + "[materials.foam]\nE = 1e9\nnu = 0.3\nrho = 0.0\n";
    expect(&text, 23, "must be positive (got 0)");
}

#[test]
fn inner_diameter_not_below_outer() {
    expect(
        &GOOD.replace(
            "{ z = 0.0, name = \"A\", od = 0.05 }",
            "{ z = 0.0, name = \"A\", od = 0.05, id = 0.05 }",
        ),
        6,
        "must be smaller than od",
    );
    expect(
        &GOOD.replace("id = 0.05, width", "id = 0.4, width"),
        7,
        "bore 0.4 must be smaller than od 0.3",
    );
}

#[test]
fn nan_and_infinite_numbers() {
    expect(
        &GOOD.replace(
            "kxx = 1e6\nkyy = 1e6\n[[bearings]]",
            "kxx = nan\nkyy = 1e6\n[[bearings]]",
        ),
        13,
        "finite number",
    );
    expect(&GOOD.replace("z = 1.0", "z = inf"), 8, "finite number");
    // Finite but absurd: 1e300 N/m would overflow the matrix norms and give wrong modes.
    expect(
        &GOOD.replace(
            "kxx = 1e6\nkyy = 1e6\n[[bearings]]",
            "kxx = 1e300\nkyy = 1e6\n[[bearings]]",
        ),
        13,
        "magnitude at most 1e30",
    );
}

#[test]
fn duplicate_names() {
    expect(
        &GOOD.replace("name = \"b2\"", "name = \"b1\""),
        16,
        "duplicate bearing name \"b1\"",
    );
    expect(
        &GOOD.replace("name = \"C\"", "name = \"A\""),
        8,
        "duplicate node name \"A\"",
    );
    let two = GOOD.to_owned() + "[[rotors]]\nname = \"r\"\nstations = [{ z = 0.0 }]\n";
    expect(&two, 21, "duplicate rotor name \"r\"");
}

#[test]
fn bearing_on_a_node_outside_any_rotor() {
    let text = GOOD.replace("node = \"C\"", "node = \"S\"")
        + "[[nodes]]\nname = \"S\"\npos = [0.0, 1.0, 0.0]\n";
    expect(&text, 17, "not on any rotor");
}

#[test]
fn table_with_unsorted_speeds() {
    let text = GOOD.replace("name = \"b2\"\nnode = \"C\"\nkxx = 1e6\nkyy = 1e6", "name = \"b2\"\nnode = \"C\"\nspeeds = [0.0, 500.0, 200.0]\nkxx = [1e6, 2e6, 3e6]\nkyy = 1e6");
    expect(&text, 18, "strictly increasing");
    let short = GOOD.replace(
        "name = \"b2\"\nnode = \"C\"\nkxx = 1e6",
        "name = \"b2\"\nnode = \"C\"\nspeeds = [0.0, 500.0]\nkxx = [1e6]",
    );
    expect(&short, 19, "has 1 values but `speeds` has 2");
}

#[test]
fn empty_model() {
    expect("format = \"whirl/1\"\n", 1, "no rotor");
    let e = fails("");
    assert!(e.to_string().contains("missing field `format`"), "{e}");
    expect(
        "format = \"whirl/1\"\n[[rotors]]\nname = \"r\"\n",
        2,
        "no stations and no nodes",
    );
}

#[test]
fn billion_element_request_is_rejected_before_allocation() {
    let text = GOOD.replace(
        "{ z = 0.0, name = \"A\", od = 0.05 }",
        "{ z = 0.0, name = \"A\", od = 0.05, n = 1000000000 }",
    );
    expect(&text, 6, "more than 200000 elements");
}

/// A value of the wrong type is reported with the path of its field and the type in words
/// ("a number", not serde's "f64").
#[test]
fn wrong_types_name_their_field() {
    expect(
        &GOOD.replace("name = \"B\", od = 0.05", "name = \"B\", od = \"0.05\""),
        7,
        "rotors[0].stations[1].od: invalid type: string \"0.05\", expected a number",
    );
    expect(
        &GOOD.replace("width = 0.05 }", "width = true }"),
        7,
        "rotors[0].stations[1].disk.width: invalid type: boolean `true`, expected a number",
    );
    expect(
        &GOOD.replace("name = \"b2\"", "name = 2"),
        16,
        "bearings[1].name: invalid type: integer `2`, expected a string",
    );
    expect(
        &GOOD.replace("width = 0.05 }", "width = 0.05, o.d = 1 }"),
        7,
        "rotors[0].stations[1].disk: unknown field `o`",
    );
    expect(
        &GOOD.replace("disk = { od = 0.3, id = 0.05, width = 0.05 }", "disk = 5"),
        7,
        "rotors[0].stations[1].disk: invalid type: integer `5`, expected a table",
    );
    expect(
        &format!("{GOOD}[materials.\"my.steel\"]\nE = \"x\"\n"),
        21,
        "materials.\"my.steel\".E: invalid type: string \"x\", expected a number",
    );
    // A `[[rotors.disks]]` entry reports its own key's line, not the table's header (GOOD
    // has 19 lines; the disk's table starts on line 20).
    let disk = |body: &str| format!("{GOOD}[[rotors.disks]]\nat = \"B\"\n{body}");
    expect(
        &disk("m = \"4\"\nIp = 0.02\n"),
        22,
        "rotors[0].disks[0].m: invalid type: string \"4\", expected a number",
    );
    expect(
        &disk("m = 4.0\nwidht = 0.02\n"),
        23,
        "rotors[0].disks[0]: unknown field `widht`, expected one of `at`, `m`, `Ip`, `Id`",
    );
    // The document's own missing field is no table's, even where the file starts with one.
    let e = fails(&GOOD.replace("format = \"whirl/1\"\n", ""));
    assert_eq!(e.message, "missing field `format`", "{e}");
    // One table where a list belongs.
    let e = fails("format = \"whirl/1\"\n[rotors]\nname = \"r\"\n");
    assert_eq!(
        e.message,
        "rotors: `[rotors]` is one table, but `rotors` is a list of tables: write `[[rotors]]` \
         for every entry",
        "{e}"
    );
    // Syntax errors have no document to name a field in.
    let e = fails(&GOOD.replace("kyy = 1e6\n[[bearings]]", "kyy = \n[[bearings]]"));
    assert!(!e.message.contains("bearings[0]"), "{e}");
}

/// TOML's bare "duplicate key" names the key and where it was set first.
#[test]
fn duplicate_keys_and_tables_say_where_the_first_is() {
    // GOOD has 19 lines; its last `[[bearings]]` entry starts on line 15.
    expect(
        &format!("{GOOD}[bearings]\nname = \"b3\"\n"),
        20,
        "duplicate key `bearings`: `[bearings]` names the list of the `[[bearings]]` entries \
         above (the last on line 15); write `[[bearings]]` to add an entry",
    );
    expect(
        &GOOD.replace(
            "kxx = 1e6\nkyy = 1e6\n[[bearings]]",
            "kxx = 1e6\nkxx = 2e6\n[[bearings]]",
        ),
        14,
        "duplicate key `kxx`: it is already set in this table, on line 13",
    );
    expect(
        &format!("{GOOD}[analysis]\nmodes = 4\n[analysis]\nthreshold = 0.8\n"),
        22,
        "duplicate key `analysis`: the table `[analysis]` is already on line 20; write its keys \
         under one header",
    );
    // A first entry written `[bearings]`, the next `[[bearings]]`.
    expect(
        &GOOD.replacen("[[bearings]]", "[bearings]", 1),
        15,
        "duplicate key `bearings`: the table `[bearings]` is already on line 10; `bearings` is \
         a list of tables: write `[[bearings]]` for every entry",
    );
    expect(
        &GOOD.replace("width = 0.05 }", "width = 0.05, od = 0.4 }"),
        7,
        "duplicate key `od`: it is already set in this table",
    );
    // The first rotor's `[rotors.rayleigh]` is not the second's: no line of it is named.
    let two = "format = \"whirl/1\"\n[[rotors]]\nname = \"a\"\n[rotors.rayleigh]\nalpha = 1.0\n\
               [[rotors]]\nname = \"b\"\nrayleigh = { alpha = 1.0 }\n[rotors.rayleigh]\n";
    expect(
        two,
        9,
        "duplicate key `rayleigh`: `rotors.rayleigh` is already defined above",
    );
    // The text of a multi-line string holds no key and no header: the first `title` is on
    // line 2, not the line of the string that reads like one, and the string's `[rotors]`
    // does not end the search.
    for inner in ["title = \"in the text\"\n", "[rotors]\ntitle = 'x'\n"] {
        for quote in ["\"\"\"", "'''"] {
            let text = GOOD.replacen(
                "\n",
                &format!("\ntitle = {quote}\n{inner}{quote} # \"\"\"\ntitle = \"again\"\n"),
                1,
            );
            let line = 4 + inner.lines().count();
            expect(
                &text,
                line,
                "duplicate key `title`: it is already set in this table, on line 2",
            );
        }
    }
    // A basic string's escaped delimiter does not end it.
    let text = GOOD.replacen(
        "\n",
        "\ntitle = \"\"\"a \\\"\"\" \ntitle = 'b'\n\"\"\"\ntitle = \"again\"\n",
        1,
    );
    expect(
        &text,
        5,
        "duplicate key `title`: it is already set in this table, on line 2",
    );
    // A line of a multi-line array that starts with `[` is no table header.
    let e = fails(&format!(
        "{GOOD}[analysis]\norders = [\n  [ {{ a = 1, a = 2 }} ],\n]\n"
    ));
    assert!(
        e.message
            .contains("duplicate key `a`: it is already set in this table"),
        "{e}"
    );
}

#[test]
fn syntax_errors_unknown_fields_and_wrong_format() {
    expect(
        &GOOD.replace("kyy = 1e6\n[[bearings]]", "kyy = \n[[bearings]]"),
        14,
        "",
    );
    expect(
        &GOOD.replace(
            "kxx = 1e6\nkyy = 1e6\n[[bearings]]",
            "kxy_typo = 1e6\nkyy = 1e6\n[[bearings]]",
        ),
        13,
        "bearings[0]: unknown field `kxy_typo`",
    );
    expect(
        &GOOD.replace("whirl/1", "whirl/9"),
        1,
        "must be \"whirl/1\"",
    );
    expect(
        &GOOD.replace(
            "kxx = 1e6\nkyy = 1e6\n[[bearings]]",
            "kxx = -1e6\nkyy = 1e6\n[[bearings]]",
        ),
        13,
        "must not be negative",
    );
}

#[test]
fn bad_nonlinear_elements_name_their_field() {
    // GOOD has 19 lines; the appended element's table starts on line 20.
    let rub = |body: &str| format!("{GOOD}[[rubs]]\n{body}");
    expect(
        &rub("node = \"Q\"\nclearance = 1e-4\nstiffness = 1e7\n"),
        21,
        "unknown node \"Q\"",
    );
    expect(
        &rub("node = \"B\"\nclearance = -1e-4\nstiffness = 1e7\n"),
        22,
        "must not be negative",
    );
    expect(
        &rub("node = \"B\"\nclearance = 1e-4\nstiffness = 0.0\n"),
        23,
        "must be positive",
    );
    let sfd = format!(
        "{GOOD}[[squeeze_films]]\nnode = \"A\"\nradius = 0.05\nlength = 0.02\nclearance = 0.0\nviscosity = 0.01\n"
    );
    expect(&sfd, 24, "must be positive");
    let crack = |body: &str| format!("{GOOD}[[cracks]]\n{body}");
    expect(
        &crack("at = \"C\"\nloss = 0.3\n"),
        21,
        "no shaft element starts at node \"C\"",
    );
    expect(&crack("at = \"A\"\nloss = 1.5\n"), 22, "[0, 1)");
    let table = GOOD.replacen(
        "kyy = 1e6\n",
        "kyy = 1e6\nforce_table = { deflection = [0.0, 1e-3], force = [0.0] }\n",
        1,
    );
    expect(&table, 15, "as many forces as deflections");
}

/// A model that builds but has nothing that vibrates (a massless disk on a spring): every
/// analysis answers without panicking, the Campbell diagram with no curves.
#[test]
fn a_model_without_mass_gives_empty_answers_not_a_panic() {
    use whirl_solver::analysis::{self, CampbellOptions};
    use whirl_solver::assembly::System;
    let text = r#"format = "whirl/1"
[[nodes]]
name = "disk"
pos = [0.0, 0.0, 0.0]
fixed = ["uz", "rx", "ry", "rz"]
[[rotors]]
name = "j"
axis = [0.0, 0.0, 1.0]
nodes = ["disk"]
[[rotors.disks]]
at = "disk"
m = 0.0
[[bearings]]
name = "k"
node = "disk"
kxx = 1e6
kyy = 1e6
"#;
    let (_, model) = load_str(text, "massless.toml").expect("it builds");
    let system = System::assemble(&model);
    let speeds = [0.0, 50.0, 100.0];
    for method in [analysis::Method::Sparse, analysis::Method::Dense] {
        let opts = CampbellOptions {
            method,
            ..Default::default()
        };
        if let Ok(c) = analysis::campbell(&model, &system, &speeds, &opts) {
            assert!(
                c.curves.is_empty(),
                "{} curves without mass",
                c.curves.len()
            );
        }
    }
}

#[test]
fn a_wrongly_typed_bearing_coefficient_says_what_the_field_takes() {
    let e = fails(&GOOD.replacen("kxx = 1e6", "kxx = \"stiff\"", 1));
    let shown = e.to_string();
    assert!(shown.starts_with("bad.toml:13:7:"), "{shown}");
    assert!(
        shown.contains("a number, or an array of numbers"),
        "{shown}"
    );
    assert!(!shown.contains("untagged"), "{shown}");
}

#[test]
fn a_station_a_hair_after_the_previous_one_is_refused() {
    // 1e-13 m between the last two stations of a 1 m rotor.
    let e = fails(&GOOD.replace(
        "{ z = 1.0, name = \"C\" }",
        "{ z = 0.5000000000001, name = \"C\" }",
    ));
    let shown = e.to_string();
    assert!(shown.starts_with("bad.toml:"), "{shown}");
    assert!(shown.contains("merge the two stations"), "{shown}");
}

/// The `[analysis]` section: each rule broken gives its field and line; a good one loads and
/// comes back the same from a saved file.
#[test]
fn analysis_settings_are_checked() {
    let with = |body: &str| format!("{GOOD}[analysis]\n{body}\n");
    expect(
        &with("speed_range = [300.0, 100.0]"),
        21,
        "analysis.speed_range: [300, 100] must be [from, to] in rad/s with 0 ≤ from < to",
    );
    expect(&with("speed_range = [0.0, 2e7]"), 21, "≤ 1e7");
    expect(
        &with("speed_count = 1"),
        21,
        "analysis.speed_count: 1 must be 2 to 2001",
    );
    expect(&with("modes = 0"), 21, "analysis.modes: 0 must be 1 to 200");
    expect(
        &with("orders = [1.0, -2.0]"),
        21,
        "analysis.orders[1]: -2 must be above 0 and at most 1000",
    );
    expect(
        &with("orders = []"),
        21,
        "analysis.orders: give at least one order",
    );
    expect(
        &with("operating = [0.0, 100.0]"),
        21,
        "analysis.operating: [0, 100] must be [from, to] in rad/s with 0 < from < to",
    );
    expect(
        &with("speed_range = [0.0, 500.0, 1000.0]"),
        21,
        "expected [from, to], two numbers in rad/s, not 3 of them",
    );
    expect(
        &with("speed_range = [0.0, 500.0]\noperating = [600.0, 700.0]"),
        22,
        "analysis.operating: [600, 700] lies outside the speed_range [0, 500]",
    );
    expect(
        &with("speed_range = [100.0, 100.00000000000003]"),
        21,
        "is too narrow to sweep",
    );
    expect(
        &with("speed_range = 100.0"),
        21,
        "analysis.speed_range: invalid type: floating point `100.0`, expected an array",
    );
    expect(
        &with("speed_count = -5"),
        21,
        "analysis.speed_count: invalid value: integer `-5`, expected a whole number (0 or more)",
    );
    expect(
        &with("modes = 6.5"),
        21,
        "analysis.modes: invalid type: floating point `6.5`, expected a whole number (0 or more)",
    );
    expect(&with("top = 3.0"), 21, "analysis: unknown field `top`");
    // A list of tables where one table belongs: the message says which header to write.
    expect(
        &format!("{GOOD}[[analysis]]\nmodes = 6\n"),
        20,
        "bad.toml:20:1: analysis: `[[analysis]]` starts an entry of a list, but `analysis` is \
         one table: write `[analysis]`",
    );
    expect(
        &format!("{GOOD}[[stator]]\nname = \"casing\"\n"),
        20,
        "bad.toml:20:1: stator: `[[stator]]` starts an entry of a list, but `stator` is one \
         table: write `[stator]`",
    );
    expect(
        &format!("{GOOD}[[materials]]\nname = \"alloy\"\n"),
        20,
        "bad.toml:20:1: materials: `[[materials]]` starts a list, but `materials` is one table \
         of named materials: write `[materials.NAME]`",
    );

    let text = with(
        "speed_range = [0.0, 500.0]\nspeed_count = 26\nmodes = 6\norders = [1.0, 2.0]\n\
         operating = [200.0, 250.0]",
    );
    let (doc, model) = load_str(&text, "good.toml").unwrap();
    let a = &doc.analysis;
    assert_eq!(a.speed_range, Some([0.0, 500.0]));
    assert_eq!(a.speed_count, Some(26));
    assert_eq!(a.modes, Some(6));
    assert_eq!(a.orders, Some(vec![1.0, 2.0]));
    assert_eq!(a.operating, Some([200.0, 250.0]));
    assert_eq!(&model.analysis, a);
    let sweep = a.sweep(101).unwrap();
    assert_eq!((sweep.len(), sweep[0], sweep[25]), (26, 0.0, 500.0));
    assert!((sweep[1] - 20.0).abs() < 1e-12);
    let saved = toml::to_string_pretty(&doc).unwrap();
    assert!(saved.contains("[analysis]"), "{saved}");
    assert_eq!(load_str(&saved, "saved.toml").unwrap().0, doc);
    // A model without the section saves none.
    let (plain, _) = load_str(GOOD, "good.toml").unwrap();
    assert!(plain.analysis.is_empty());
    assert!(!toml::to_string_pretty(&plain).unwrap().contains("analysis"));
}

/// Fixed-length arrays take exactly their count: a longer one was cut to its first numbers
/// without a word (a fourth gravity component, a third cubic coefficient were dropped).
#[test]
fn fixed_length_arrays_take_exactly_their_count() {
    expect(
        &GOOD.replace(
            "format = \"whirl/1\"",
            "format = \"whirl/1\"\ngravity = [0.0, -9.81, 0.0, 7.0]",
        ),
        2,
        "expected 3 numbers, not 4 of them",
    );
    expect(
        &GOOD.replace(
            "kyy = 1e6\n[[bearings]]",
            "kyy = 1e6\ncubic = [1e12, 1e12, 5.0]\n[[bearings]]",
        ),
        15,
        "expected 2 numbers, not 3 of them",
    );
    expect(
        &GOOD.replace("name = \"r\"", "name = \"r\"\naxis = [0.0, 1.0]"),
        4,
        "expected 3 numbers, not 2 of them",
    );
}
