//! The scene file's JSON Schema (`icemill schema`): schemars' from the raw structs, with
//! the rules that the validation itself applies written into it.

use super::*;

/// The JSON Schema (draft 2020-12) of the scene file, from the raw structs that read it
/// (every field with its doc, unit and default; unknown fields refused) and from the rules
/// the scene's validation applies ([`field_rules`]): the required fields, numeric ranges,
/// the mesh size's forms and the fields that exclude each other. What it cannot say
/// (bounds that follow another field, such as `time.output_interval_s <= time.end_s`) the
/// scene's own validation says; `tests/inputs/schema.rs` runs both on the same cases.
pub fn json_schema() -> String {
    let mut schema = schemars::schema_for!(raw::RawScene);
    schema.insert("title".into(), "icemill scene".into());
    let mut value = schema.to_value();
    for r in field_rules() {
        schema_rule(&mut value, &r);
    }
    // The forms of `mesh.size`, as `parse_size` reads them.
    if let Some(size) = value.pointer_mut("/$defs/RawMesh/properties/size") {
        let description = size["description"].clone();
        *size = serde_json::json!({
            "description": description,
            "anyOf": [
                {"type": "string", "pattern": MESH_SIZE_PATTERN},
                {"type": "number", "exclusiveMinimum": 0.0}
            ]
        });
    }
    value
        .pointer_mut("/properties/effects")
        .expect("the scene has effects")["uniqueItems"] = true.into();
    let window = value
        .pointer_mut("/$defs/RawPost/properties/window_s")
        .expect("post has window_s");
    window["minItems"] = 2.into();
    window["maxItems"] = 2.into();
    window["items"]["minimum"] = 0.0.into();
    for (def, a, b) in [
        ("RawPropeller", "generator", "stl"),
        ("RawTime", "mass_scaling_dt_s", "mass_scaling_ratio"),
    ] {
        let given = serde_json::json!({"not": {"type": "null"}});
        value["$defs"][def]["not"] = serde_json::json!({
            "required": [a, b],
            "properties": {a: given, b: given}
        });
    }
    let mut text = serde_json::to_string_pretty(&value).expect("a schema serialises");
    text.push('\n');
    text
}

/// `S1`..`S4` or `d/N` with N > 0 (a plain decimal), spaces around allowed.
pub const MESH_SIZE_PATTERN: &str =
    r"^\s*(S[1-4]|[dD]/\s*(0*[1-9][0-9]*(\.[0-9]*)?|0*\.[0-9]*[1-9][0-9]*))\s*$";

/// The JSON pointer of the object schema that `pointer` names, through `$ref` and the
/// non-null branch of an `anyOf`.
pub(super) fn object_at(root: &serde_json::Value, mut pointer: String) -> String {
    loop {
        let node = &root.pointer(&pointer).expect("a pointer into the schema");
        if let Some(r) = node.get("$ref").and_then(|r| r.as_str()) {
            pointer = r.trim_start_matches('#').to_string();
        } else if let Some(any) = node.get("anyOf").and_then(|a| a.as_array()) {
            let i = any
                .iter()
                .position(|b| b.get("type").and_then(|t| t.as_str()) != Some("null"))
                .expect("an anyOf with a non-null branch");
            pointer = format!("{pointer}/anyOf/{i}");
        } else {
            return pointer;
        }
    }
}

/// Write one validation rule into the schema at its dotted path.
pub(super) fn schema_rule(root: &mut serde_json::Value, rule: &FieldRule) {
    let keys: Vec<&str> = rule.path.split('.').collect();
    let mut parent = String::new();
    for (n, key) in keys.iter().enumerate() {
        let object = object_at(root, parent);
        let property = format!("{object}/properties/{key}");
        assert!(
            root.pointer(&property).is_some(),
            "the schema has no field {}",
            rule.path
        );
        let last = n + 1 == keys.len();
        if rule.rule == Rule::Required {
            let required = &mut root.pointer_mut(&object).unwrap()["required"];
            if required.is_null() {
                *required = serde_json::json!([]);
            }
            let list = required.as_array_mut().expect("`required` is a list");
            if !list.iter().any(|k| k == key) {
                list.push((*key).into());
            }
            let node = root.pointer_mut(&property).unwrap();
            // Given means not null, and a default would be a value the field lacks.
            let node = node.as_object_mut().unwrap();
            node.remove("default");
            if let Some(serde_json::Value::Array(types)) = node.get_mut("type") {
                types.retain(|t| t != "null");
                if types.len() == 1 {
                    let only = types[0].clone();
                    node.insert("type".into(), only);
                }
            }
        }
        if last {
            if let Rule::Number {
                lo,
                hi,
                open_lo,
                open_hi,
            } = rule.rule
            {
                let node = root.pointer_mut(&property).unwrap();
                if lo.is_finite() {
                    node[if open_lo {
                        "exclusiveMinimum"
                    } else {
                        "minimum"
                    }] = lo.into();
                }
                if hi.is_finite() {
                    node[if open_hi {
                        "exclusiveMaximum"
                    } else {
                        "maximum"
                    }] = hi.into();
                }
            }
        }
        parent = property;
    }
}
