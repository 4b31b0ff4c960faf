"""Checks a protobuf-encoded rrtrace MCAP against the JSON-encoded recording of the same run,
with the `mcap` Python reader and `mcap-protobuf-support` (which decodes each message from
the FileDescriptorSet in its channel's schema, without rrtrace's code):

    python3 .ci/check_protobuf.py RUN.protobuf.mcap RUN.json.mcap

Every channel of the JSON file must exist in the protobuf file with the same schema name, the
same number of messages and the same log times, and every message must hold the same values
(fields the JSON leaves out must be defaults in the protobuf one). Prints one line per topic.
"""
import json
import sys

from google.protobuf.descriptor import FieldDescriptor
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

MISSING = object()


class EnumValue:
    """An enum value: rrtrace's JSON writes the name, Foxglove's JSON the number."""

    def __init__(self, name, number):
        self.name, self.number = name, number

    def matches(self, j):
        return j == self.name if isinstance(j, str) else j == self.number


def repeated(field):
    # protobuf 6+ has `is_repeated`; `label` is gone in 7.
    if hasattr(field, "is_repeated"):
        return field.is_repeated
    return field.label == FieldDescriptor.LABEL_REPEATED


def plain(msg):
    """A protobuf message as plain values (Values wrappers and Timestamps unwrapped)."""
    out = {}
    for field in msg.DESCRIPTOR.fields:
        value = getattr(msg, field.name)
        if repeated(field):
            value = [plain(v) if field.type == FieldDescriptor.TYPE_MESSAGE else v for v in value]
        elif field.type == FieldDescriptor.TYPE_MESSAGE:
            value = plain(value) if msg.HasField(field.name) else None
        elif field.has_presence and not msg.HasField(field.name):
            value = None
        elif field.type == FieldDescriptor.TYPE_ENUM:
            value = EnumValue(field.enum_type.values_by_number[value].name, value)
        out[field.name] = value
    if msg.DESCRIPTOR.full_name == "rrtrace.Values":
        return out["values"]
    if msg.DESCRIPTOR.full_name in ("google.protobuf.Timestamp", "google.protobuf.Duration"):
        return {"sec": out["seconds"], "nsec": out["nanos"]}
    return out


def is_default(v):
    if isinstance(v, EnumValue):
        return v.number == 0
    return v in (None, 0, 0.0, False, "", []) or (isinstance(v, dict) and all(is_default(x) for x in v.values()))


def same(j, p, where):
    if isinstance(p, EnumValue):
        if not p.matches(j):
            raise AssertionError(f"{where}: {j!r} vs enum {p.name} ({p.number})")
    elif isinstance(j, dict):
        if not isinstance(p, dict):
            raise AssertionError(f"{where}: {j!r} vs {p!r}")
        for key in set(j) | set(p):
            jv, pv = j.get(key, MISSING), p.get(key, MISSING)
            if pv is MISSING:
                raise AssertionError(f"{where}.{key}: not in the protobuf message")
            if jv is MISSING:
                if not is_default(pv):
                    raise AssertionError(f"{where}.{key}: {pv!r} in protobuf, absent in JSON")
                continue
            if isinstance(jv, (dict, list)) and isinstance(pv, str):
                pv = json.loads(pv)  # a field carried as JSON text (the planner's parameters)
            same(jv, pv, f"{where}.{key}")
    elif isinstance(j, list):
        if not isinstance(p, list) or len(j) != len(p):
            raise AssertionError(f"{where}: {j!r} vs {p!r}")
        for k, (a, b) in enumerate(zip(j, p)):
            same(a, b, f"{where}[{k}]")
    elif isinstance(j, bool) or isinstance(j, str) or j is None:
        if j != p:
            raise AssertionError(f"{where}: {j!r} vs {p!r}")
    elif isinstance(j, (int, float)):
        if float(j) != float(p):
            raise AssertionError(f"{where}: {j!r} vs {p!r}")
    else:
        raise AssertionError(f"{where}: unexpected {j!r}")


def main(proto_path, json_path):
    with open(json_path, "rb") as f:
        json_msgs = {}
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert channel.message_encoding == "json", channel
            json_msgs.setdefault(channel.topic, []).append((schema.name, message.log_time, json.loads(message.data)))
    with open(proto_path, "rb") as f:
        proto_msgs = {}
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf", channel
            proto_msgs.setdefault(channel.topic, []).append((schema.name, message.log_time, plain(decoded)))
    assert set(json_msgs) == set(proto_msgs), (sorted(json_msgs), sorted(proto_msgs))
    for topic in sorted(json_msgs):
        js, ps = json_msgs[topic], proto_msgs[topic]
        assert len(js) == len(ps), (topic, len(js), len(ps))
        for k, ((jn, jt, jv), (pn, pt, pv)) in enumerate(zip(js, ps)):
            assert jn == pn and jt == pt, (topic, k, jn, pn, jt, pt)
            same(jv, pv, f"{topic}#{k}")
        print(f"{topic}: {len(ps)} messages ({ps[0][0]}) decode to the JSON recording's values")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
