//! The C header and the Python `ctypes` module of the wire types, generated from
//! their descriptions ([`crate::wire`]) and the service catalog
//! ([`crate::services::catalog`]): every type a service carries, the types inside
//! it, the coded bytes' values, the iceoryx2 type names and the service names.
//! Checked in under `ipc-schema/bindings/`; `cargo run -p ipc-schema --example
//! gen-bindings` rewrites them and a test fails while they are stale.

use std::fmt::Write;

use crate::services::{ServiceInfo, catalog};
use crate::wire::{Codes, Kind, Scalar, TypeInfo};
use crate::{MAX_CLOUD_POINTS, SCHEMA_VERSION, services::SCHEMA_ATTRIBUTE};

/// The command that regenerates the checked-in files.
pub const REGENERATE: &str = "cargo run -p ipc-schema --example gen-bindings";

/// The checked-in files, relative to the `ipc-schema` directory, and their contents.
pub fn files() -> [(&'static str, String); 2] {
    [
        ("bindings/fleetlab.h", c_header()),
        ("bindings/fleetlab_types.py", python_module()),
    ]
}

/// Every type on a service and inside one, each after the types it contains; and
/// every coded byte's value set, in order of first use.
pub fn wire_types() -> (Vec<&'static TypeInfo>, Vec<&'static Codes>) {
    fn visit(
        kind: &'static Kind,
        types: &mut Vec<&'static TypeInfo>,
        codes: &mut Vec<&'static Codes>,
    ) {
        match kind {
            Kind::Scalar(_) => {}
            Kind::Code(c) => {
                if !codes.contains(c) {
                    codes.push(*c);
                }
            }
            Kind::Array { elem, .. } => visit(elem, types, codes),
            Kind::Struct(info) => add(info, types, codes),
        }
    }
    fn add(
        info: &'static TypeInfo,
        types: &mut Vec<&'static TypeInfo>,
        codes: &mut Vec<&'static Codes>,
    ) {
        if types.contains(&info) {
            return;
        }
        for field in info.fields {
            visit(&field.kind, types, codes);
        }
        types.push(info);
    }
    let (mut types, mut codes) = (Vec::new(), Vec::new());
    for service in catalog() {
        for info in service.user_header.into_iter().chain([service.payload]) {
            add(info, &mut types, &mut codes);
        }
    }
    (types, codes)
}

/// `MissionCommandKind` → `MISSION_COMMAND_KIND`.
fn upper_snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

fn qos_summary(service: &ServiceInfo) -> String {
    let q = &service.qos;
    format!(
        "{} payload; history {}, subscriber buffer {}, borrowed {}, publishers {}, subscribers {}, nodes {}; link {:?}",
        if service.slice { "slice" } else { "fixed-size" },
        q.history_size,
        q.subscriber_max_buffer_size,
        q.subscriber_max_borrowed_samples,
        q.max_publishers,
        q.max_subscribers,
        q.max_nodes(),
        service.link,
    )
}

const HEADER_NOTE: &str = "Generated from ipc-schema's wire types: do not edit; regenerate with";

fn c_scalar(s: Scalar) -> &'static str {
    match s {
        Scalar::U8 => "uint8_t",
        Scalar::U16 => "uint16_t",
        Scalar::U32 => "uint32_t",
        Scalar::U64 => "uint64_t",
        Scalar::F32 => "float",
        Scalar::F64 => "double",
    }
}

/// The C declaration of a field: its element type and its array dimensions.
fn c_field(kind: &Kind, name: &str) -> String {
    let mut dims = String::new();
    let mut kind = kind;
    while let Kind::Array { elem, len } = kind {
        write!(dims, "[{len}]").unwrap();
        kind = *elem;
    }
    let (ty, note) = match kind {
        Kind::Scalar(s) => (c_scalar(*s).to_owned(), String::new()),
        Kind::Code(codes) => (
            "uint8_t".to_owned(),
            format!(
                " /* {}: FLEETLAB_{}_* */",
                codes.name,
                upper_snake(codes.name)
            ),
        ),
        Kind::Struct(info) => (format!("fleetlab_{}", info.name), String::new()),
        Kind::Array { .. } => unreachable!(),
    };
    format!("    {ty} {name}{dims};{note}")
}

/// `fleetlab.h`: one struct per wire type (natural alignment, no packing), static
/// assertions on every size, alignment and offset, the coded values, type names and
/// service names.
pub fn c_header() -> String {
    let (types, codes) = wire_types();
    let mut h = String::new();
    let w = &mut h;
    writeln!(
        w,
        "/* fleetlab wire types. {HEADER_NOTE}\n * `{REGENERATE}`. */"
    )
    .unwrap();
    writeln!(w, "#ifndef FLEETLAB_H\n#define FLEETLAB_H\n").unwrap();
    writeln!(w, "#include <stddef.h>\n#include <stdint.h>\n").unwrap();
    writeln!(w, "#define FLEETLAB_SCHEMA_VERSION {SCHEMA_VERSION}").unwrap();
    writeln!(
        w,
        "/* Every service carries this attribute, the schema version in decimal. */"
    )
    .unwrap();
    writeln!(
        w,
        "#define FLEETLAB_SCHEMA_ATTRIBUTE \"{SCHEMA_ATTRIBUTE}\""
    )
    .unwrap();
    writeln!(w, "#define FLEETLAB_MAX_CLOUD_POINTS {MAX_CLOUD_POINTS}\n").unwrap();
    for c in &codes {
        writeln!(
            w,
            "/* {}: a uint8_t holding one of these (any other byte is rejected). */",
            c.name
        )
        .unwrap();
        for (name, value) in c.values {
            writeln!(
                w,
                "#define FLEETLAB_{}_{} {value}",
                upper_snake(c.name),
                upper_snake(name)
            )
            .unwrap();
        }
        writeln!(w).unwrap();
    }
    for info in &types {
        let ty = format!("fleetlab_{}", info.name);
        writeln!(
            w,
            "#define FLEETLAB_{}_TYPE_NAME \"{}\"",
            upper_snake(info.name),
            info.type_name
        )
        .unwrap();
        writeln!(w, "typedef struct {ty} {{").unwrap();
        for field in info.fields {
            writeln!(w, "{}", c_field(&field.kind, field.name)).unwrap();
        }
        writeln!(w, "}} {ty};").unwrap();
        writeln!(
            w,
            "_Static_assert(sizeof({ty}) == {}, \"size of {ty}\");",
            info.size
        )
        .unwrap();
        writeln!(
            w,
            "_Static_assert(_Alignof({ty}) == {}, \"alignment of {ty}\");",
            info.align
        )
        .unwrap();
        for field in info.fields {
            writeln!(
                w,
                "_Static_assert(offsetof({ty}, {0}) == {1}, \"offset of {ty}.{0}\");",
                field.name, field.offset
            )
            .unwrap();
        }
        writeln!(w).unwrap();
    }
    writeln!(
        w,
        "/* Service names (inside the run's iceoryx2 namespace: `lab env`); each\n * pub/sub service has an event service of the same name, notified after each send. */"
    )
    .unwrap();
    for s in catalog() {
        writeln!(
            w,
            "/* {}{}: {} */",
            s.payload.name,
            s.user_header
                .map(|h| format!(", user header {}", h.name))
                .unwrap_or_default(),
            qos_summary(&s)
        )
        .unwrap();
        writeln!(
            w,
            "#define FLEETLAB_SERVICE_{} \"{}\"",
            s.function.to_ascii_uppercase(),
            s.pattern
        )
        .unwrap();
    }
    writeln!(w, "\n#endif /* FLEETLAB_H */").unwrap();
    h
}

fn py_scalar(s: Scalar) -> &'static str {
    match s {
        Scalar::U8 => "ctypes.c_uint8",
        Scalar::U16 => "ctypes.c_uint16",
        Scalar::U32 => "ctypes.c_uint32",
        Scalar::U64 => "ctypes.c_uint64",
        Scalar::F32 => "ctypes.c_float",
        Scalar::F64 => "ctypes.c_double",
    }
}

fn py_type(kind: &Kind) -> String {
    match kind {
        Kind::Scalar(s) => py_scalar(*s).to_owned(),
        Kind::Code(_) => "ctypes.c_uint8".to_owned(),
        Kind::Array { elem, len } => format!("{} * {len}", py_type(elem)),
        Kind::Struct(info) => info.name.to_owned(),
    }
}

/// `fleetlab_types.py`: one `ctypes.Structure` per wire type with the
/// `type_name()` the `iceoryx2` package opens services by, an `IntEnum` per coded
/// byte, the layout checked on import, and the service names and QoS. (A field
/// named like a Python keyword, `FaultRequest.from`, is read with `getattr`.)
pub fn python_module() -> String {
    let (types, codes) = wire_types();
    let mut p = String::new();
    let w = &mut p;
    writeln!(
        w,
        "\"\"\"fleetlab wire types for the `iceoryx2` package (ctypes payloads).\n\n{HEADER_NOTE}\n`{REGENERATE}`.\n\"\"\"\n"
    )
    .unwrap();
    writeln!(w, "import ctypes\nimport enum\n").unwrap();
    writeln!(w, "SCHEMA_VERSION = {SCHEMA_VERSION}").unwrap();
    writeln!(w, "SCHEMA_ATTRIBUTE = \"{SCHEMA_ATTRIBUTE}\"").unwrap();
    writeln!(w, "MAX_CLOUD_POINTS = {MAX_CLOUD_POINTS}").unwrap();
    for c in &codes {
        if c.name == "bool" {
            continue;
        }
        writeln!(
            w,
            "\n\nclass {}(enum.IntEnum):\n    \"\"\"A uint8 field's values (any other byte is rejected).\"\"\"\n",
            c.name
        )
        .unwrap();
        for (name, value) in c.values {
            writeln!(w, "    {} = {value}", upper_snake(name)).unwrap();
        }
    }
    for info in &types {
        writeln!(w, "\n\nclass {}(ctypes.Structure):", info.name).unwrap();
        let coded: Vec<String> = info
            .fields
            .iter()
            .filter_map(|f| match &f.kind {
                Kind::Code(c) => Some(format!("{}: {}", f.name, c.name)),
                _ => None,
            })
            .collect();
        if !coded.is_empty() {
            writeln!(w, "    \"\"\"uint8 fields: {}.\"\"\"\n", coded.join(", ")).unwrap();
        }
        writeln!(w, "    _fields_ = [").unwrap();
        for field in info.fields {
            writeln!(w, "        (\"{}\", {}),", field.name, py_type(&field.kind)).unwrap();
        }
        writeln!(w, "    ]\n").unwrap();
        writeln!(
            w,
            "    @staticmethod\n    def type_name() -> str:\n        \"\"\"The iceoryx2 type name.\"\"\"\n        return \"{}\"",
            info.type_name
        )
        .unwrap();
    }
    writeln!(
        w,
        "\n\n# Size, alignment and field offsets of each type, as Rust lays them out.\n_LAYOUT = {{"
    )
    .unwrap();
    for info in &types {
        let offsets: Vec<String> = info
            .fields
            .iter()
            .map(|f| format!("\"{}\": {}", f.name, f.offset))
            .collect();
        writeln!(
            w,
            "    {}: ({}, {}, {{{}}}),",
            info.name,
            info.size,
            info.align,
            offsets.join(", ")
        )
        .unwrap();
    }
    writeln!(
        w,
        "}}\nfor _type, (_size, _align, _offsets) in _LAYOUT.items():\n    assert (ctypes.sizeof(_type), ctypes.alignment(_type)) == (_size, _align), _type\n    for _name, _offset in _offsets.items():\n        assert getattr(_type, _name).offset == _offset, (_type, _name)"
    )
    .unwrap();
    writeln!(
        w,
        "\n# Service name patterns (inside the run's iceoryx2 namespace: `lab env`): payload,\n# user header, whether the payload is a slice, and the QoS the service is created with.\nSERVICES = {{"
    )
    .unwrap();
    for s in catalog() {
        let q = &s.qos;
        writeln!(
            w,
            "    \"{}\": {{\"pattern\": \"{}\", \"payload\": {}, \"user_header\": {}, \"slice\": {}, \"history_size\": {}, \"subscriber_max_buffer_size\": {}, \"max_publishers\": {}, \"max_subscribers\": {}, \"max_nodes\": {}}},",
            s.function,
            s.pattern,
            s.payload.name,
            s.user_header.map_or("None", |h| h.name),
            if s.slice { "True" } else { "False" },
            q.history_size,
            q.subscriber_max_buffer_size,
            q.max_publishers,
            q.max_subscribers,
            q.max_nodes(),
        )
        .unwrap();
    }
    writeln!(w, "}}").unwrap();
    p
}
