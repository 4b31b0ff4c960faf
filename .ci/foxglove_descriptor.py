"""Writes foxglove.SceneUpdate's FileDescriptorSet (with every file it depends on, dependencies
first), as vendored in crates/rrtrace-core/src/sink/schemas/foxglove.SceneUpdate.fds.

    python3 -m venv /tmp/pb && /tmp/pb/bin/pip install foxglove-schemas-protobuf==0.4.0 protobuf==7.37.0
    /tmp/pb/bin/python .ci/foxglove_descriptor.py crates/rrtrace-core/src/sink/schemas/foxglove.SceneUpdate.fds

CI runs it into a temporary file and compares the bytes with the vendored copy.
"""
import sys

from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf import descriptor_pb2


def add(fd, seen, out):
    for dep in fd.dependencies:
        add(dep, seen, out)
    if fd.name in seen:
        return
    seen.add(fd.name)
    proto = descriptor_pb2.FileDescriptorProto()
    fd.CopyToProto(proto)
    out.file.append(proto)


fds = descriptor_pb2.FileDescriptorSet()
add(SceneUpdate.DESCRIPTOR.file, set(), fds)
with open(sys.argv[1], "wb") as f:
    f.write(fds.SerializeToString())
