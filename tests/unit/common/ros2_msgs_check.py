#!/usr/bin/env python3
"""The ROS 2 messages iwm publishes (idl/ros2/*.idl) against their ROS 2 definitions: the
standard ones as ROS 2 defines them (builtin_interfaces/Time, std_msgs/Header,
geometry_msgs/Point and PointStamped), iwm_msgs against deploy/ros2/iwm_msgs/msg/*.msg, field
by field, in order, with ROS 2's IDL mapping (rosidl: float64 -> double, uint32 -> unsigned
long, T[] -> sequence<T>, pkg/T -> pkg::msg::dds_::T_). Usage: ros2_msgs_check.py SOURCE_DIR"""
import os
import re
import sys

ROS_STANDARD = {
    "builtin_interfaces/Time": ["int32 sec", "uint32 nanosec"],
    "std_msgs/Header": ["builtin_interfaces/Time stamp", "string frame_id"],
    "geometry_msgs/Point": ["float64 x", "float64 y", "float64 z"],
    "geometry_msgs/PointStamped": ["std_msgs/Header header", "geometry_msgs/Point point"],
    "sensor_msgs/PointField": ["string name", "uint32 offset", "uint8 datatype", "uint32 count"],
    "sensor_msgs/PointCloud2": ["std_msgs/Header header", "uint32 height", "uint32 width",
                                "sensor_msgs/PointField[] fields", "bool is_bigendian",
                                "uint32 point_step", "uint32 row_step", "uint8[] data",
                                "bool is_dense"],
    "sensor_msgs/RegionOfInterest": ["uint32 x_offset", "uint32 y_offset", "uint32 height",
                                     "uint32 width", "bool do_rectify"],
    "sensor_msgs/CameraInfo": ["std_msgs/Header header", "uint32 height", "uint32 width",
                               "string distortion_model", "float64[] d", "float64[9] k",
                               "float64[9] r", "float64[12] p", "uint32 binning_x",
                               "uint32 binning_y", "sensor_msgs/RegionOfInterest roi"],
    "sensor_msgs/JointState": ["std_msgs/Header header", "string[] name", "float64[] position",
                               "float64[] velocity", "float64[] effort"],
}
PRIMITIVE = {"float64": "double", "float32": "float", "int32": "long", "uint32": "unsigned long",
             "int64": "long long", "uint64": "unsigned long long", "bool": "boolean",
             "string": "string", "uint8": "octet", "int8": "char"}


def idl_structs(path):
    text = open(path).read()
    text = re.sub(r"//[^\n]*", "", text)
    out = {}
    mods = []
    for tok in re.finditer(r"module\s+(\w+)\s*\{|struct\s+(\w+)\s*\{([^}]*)\}|\}", text):
        if tok.group(1):
            mods.append(tok.group(1))
        elif tok.group(2):
            members = []
            for m in tok.group(3).split(";"):
                m = " ".join(m.split())
                if m:
                    members.append(m)
            out["::".join(mods + [tok.group(2)])] = members
        elif mods:
            mods.pop()
    return out


def idl_type(ros_type, pkg):
    array = re.match(r"(.+)\[(\d*)\]$", ros_type)
    base = array.group(1) if array else ros_type
    if base in PRIMITIVE:
        t = PRIMITIVE[base]
    else:
        p, _, name = base.rpartition("/")
        t = "%s::msg::dds_::%s_" % (p or pkg, name)
    if array and array.group(2) == "":
        return "sequence<%s>" % t, ""
    return t, ("[%s]" % array.group(2) if array else "")


def expected(fields, pkg):
    out = []
    for f in fields:
        ros_type, name = f.split()
        t, suffix = idl_type(ros_type, pkg)
        out.append("%s %s%s" % (t, name, suffix))
    return out


def main():
    src = sys.argv[1]
    structs = {}
    for f in ("builtin_interfaces", "std_msgs", "geometry_msgs", "sensor_msgs", "iwm_msgs"):
        structs.update(idl_structs(os.path.join(src, "idl/ros2/%s.idl" % f)))
    wanted = dict(ROS_STANDARD)
    msg_dir = os.path.join(src, "deploy/ros2/iwm_msgs/msg")
    for m in sorted(os.listdir(msg_dir)):
        lines = [l.split("#")[0].strip() for l in open(os.path.join(msg_dir, m))]
        wanted["iwm_msgs/" + m[:-4]] = [l for l in lines if l]
    bad = 0
    for ros_name, fields in wanted.items():
        pkg, _, name = ros_name.partition("/")
        key = "%s::msg::dds_::%s_" % (pkg, name)
        have = structs.get(key)
        want = expected(fields, pkg)
        if have != want:
            bad += 1
            print("MISMATCH %s (%s):\n  idl: %s\n  ros: %s" % (ros_name, key, have, want))
        else:
            print("ok %s = %s (%d fields)" % (ros_name, key, len(want)))
    extra = set(structs) - {"%s::msg::dds_::%s_" % (n.partition("/")[0], n.partition("/")[2])
                            for n in wanted}
    for e in sorted(extra):
        bad += 1
        print("MISMATCH %s: in the IDL, no ROS 2 definition" % e)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
