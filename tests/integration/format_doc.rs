//! `docs/format.md` against the code: its topic reference (every event topic, its schema
//! name, its fields in protobuf order with their types and meanings) is generated from the
//! event types and must match the document (re-bless with `RRTRACE_BLESS=1 cargo test
//! --release --test integration format_doc`); the derived topics, the metadata keys and the
//! attachments it names are the ones a recording holds.

use crate::cases::check_section;
use crate::common::{plan_into, root};
use rrtrace::event::{payload_schema, payload_shape, EventKind};
use rrtrace::proto::schema::Shape;

fn type_name(shape: &Shape) -> String {
    match shape {
        Shape::Bool => "bool".into(),
        Shape::Uint32 => "uint32".into(),
        Shape::Uint64 => "uint64".into(),
        Shape::Int32 => "int32".into(),
        Shape::Int64 => "int64".into(),
        Shape::Double => "double".into(),
        Shape::Str => "string".into(),
        Shape::Bytes => "bytes".into(),
        Shape::Json => "string (JSON text)".into(),
        Shape::Enum { values, .. } => format!("enum: {}", values.join(" \\| ")),
        Shape::Message { name, .. } => format!("rrtrace.{name}"),
        Shape::Optional(inner) => match &**inner {
            Shape::Repeated(_) => "optional rrtrace.Values".into(),
            other => format!("optional {}", type_name(other)),
        },
        Shape::Repeated(inner) => match &**inner {
            Shape::Repeated(_) => "repeated rrtrace.Values".into(),
            other => format!("repeated {}", type_name(other)),
        },
    }
}

/// The generated reference: one section per event topic.
fn topic_reference() -> String {
    let mut out = String::new();
    for &kind in EventKind::ALL {
        let shape = payload_shape(kind).unwrap();
        let Shape::Message { fields, .. } = shape else { panic!("{kind:?} is not a message") };
        let schema = payload_schema(kind);
        let describe = |v: &serde_json::Value| {
            v.get("description").and_then(|d| d.as_str()).unwrap_or("").replace('\n', " ").replace('|', "\\|")
        };
        out += &format!("#### `{}` (`{}`)\n\n{}\n\n", kind.topic(), kind.schema_name(), describe(&schema));
        out += "| # | field | type (protobuf) | meaning |\n| --- | --- | --- | --- |\n";
        for (k, (name, shape)) in fields.iter().enumerate() {
            let meaning = schema.get("properties").and_then(|p| p.get(*name)).map(describe).unwrap_or_default();
            out += &format!("| {} | `{name}` | {} | {meaning} |\n", k + 1, type_name(shape));
        }
        out += "\n";
    }
    out
}

#[test]
fn the_topic_reference_matches_the_event_types() {
    check_section(&root().join("docs/format.md"), "topics", &topic_reference());
}

#[test]
fn the_document_names_every_channel_metadata_key_and_attachment_a_recording_holds() {
    let doc = std::fs::read_to_string(root().join("docs/format.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (out, mcap, _) = plan_into(dir.path(), "t", "maps/tutorial.toml", &["--max-iter", "50"]);
    assert!(out.status.code().is_some(), "{out:?}");
    let bytes = std::fs::read(&mcap).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut missing = Vec::new();
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
        for name in [format!("`{}`", channel.topic), format!("`{schema}`")] {
            if !doc.contains(&name) {
                missing.push(name);
            }
        }
    }
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        match record.unwrap() {
            mcap::records::Record::Metadata(m) => {
                for key in m.metadata.keys() {
                    if !doc.contains(&format!("`{key}`")) {
                        missing.push(format!("metadata key `{key}`"));
                    }
                }
            }
            mcap::records::Record::Attachment { header, .. } if !doc.contains(&format!("`{}`", header.name)) => {
                missing.push(format!("attachment `{}`", header.name));
            }
            _ => {}
        }
    }
    assert!(missing.is_empty(), "docs/format.md does not name: {missing:?}");
    assert!(doc.contains(&format!("version {}", rrtrace::event::FORMAT_VERSION)), "names the current format version");
}

/// The version the document describes, in its opening and its metadata table, is the one the
/// code writes (and the JSON Lines header's limit is that version too).
#[test]
fn the_document_describes_the_format_version_the_code_writes() {
    let doc = std::fs::read_to_string(root().join("docs/format.md")).unwrap();
    let v = rrtrace::event::FORMAT_VERSION;
    assert!(
        doc.contains(&format!("describes event format **version {v}**")),
        "docs/format.md's opening names another version"
    );
    assert!(
        doc.contains(&format!("the event format version (version {v} today)")),
        "the metadata table names another version"
    );
    assert!(doc.contains(&format!("must be\n  at most {v};")), "the JSON Lines header's limit names another version");
    // Every "version N" the document names is one the code reads.
    for (i, _) in doc.match_indices("version ") {
        let digits: String = doc[i + 8..].chars().take_while(|c| c.is_ascii_digit()).collect();
        if let Ok(n) = digits.parse::<u32>() {
            assert!(n <= v, "docs/format.md names version {n}, newer than the code's {v}");
        }
    }
}
