#!/usr/bin/python3
# RosidlParity: curb's generated DDS IDL against ROS 2's own reading of the same .msg/.srv files.
#
# usage: /usr/bin/python3 rosidl_parity_test.py IDL_DIR PACKAGE_DIR [PACKAGE_DIR...]
#   IDL_DIR      CURB_MSGS_IDL_DIR of the build (<IDL_DIR>/<pkg>/{msg,srv}/<Name>.idl, written by
#                curb_msg2idl, target curb_msgs_idl)
#   PACKAGE_DIR  a folder with msg/*.msg and/or srv/*.srv (idl/curb_msgs, idl/ros/<pkg>); the
#                package name is package.xml's <name>, else the folder's name
#
# Why: Curb never runs ROS 2's generators. Its own tool (idl/tools/msg2idl.cpp) turns the
# interface files into the DDS IDL that fastddsgen compiles into the types on the wire. A ROS 2
# node builds the same files with rosidl. If curb_msg2idl reads a line differently from rosidl
# (a type, an array bound, a field order, a constant), both sides still build and run, but their
# CDR no longer matches: samples are dropped or decoded as garbage. This test makes that drift
# a test failure that names the file and the field.
#
# How: both sides are read by Debian's real ROS 2 tools (python3-rosidl 3.3.1), never by a
# parser of our own:
#   - the ROS 2 side: rosidl_adapter.parser.parse_message_file / parse_service_file, exactly as
#     rosidl_generate_interfaces reads a .msg/.srv; each type is rendered to its IDL spelling by
#     rosidl_adapter.msg.get_idl_type (ROS 2's own .msg -> .idl type table: float64 -> double,
#     char -> uint8, T[] -> sequence<T>, T[<=N] -> sequence<T, N>, string<=N -> string<N>, ...);
#   - curb's side: the generated .idl through rosidl_parser's grammar and its AST helpers
#     (rosidl_parser.parser.get_ast_from_idl_string, add_message_members,
#     get_abstract_type_from_const_expr, ...), giving rosidl_parser.definition types
#     (unsigned long long -> uint64, sequence<T, N> -> BoundedSequence, ...).
# parse_idl_file itself is not called on curb's files, for two reasons that are conventions, not
# drift: (1) curb's files carry an include guard (#ifndef/#define/#endif) and rosidl_parser's
# grammar knows only #include: the three guard lines are checked and blanked, nothing else is
# touched; (2) curb's files are the DDS form of rmw (rosidl_generator_dds_idl): module
# <pkg>::<msg|srv>::dds_, struct <Name>_ / <Name>_Request_ / <Name>_Response_, constants in module
# <Name>_Constants, which parse_idl_file's top level (written for the ROS form <Name>,
# <Name>_Request, <Name>__Constants... ) rejects for services and misses for constants. This
# script checks that DDS naming explicitly instead, then hands each struct to the same helpers
# parse_idl_file uses.
#
# Compared, per interface file (for a .srv: the Request and the Response separately):
#   - the struct exists under the expected DDS module and name, and no other struct does;
#   - the fields: same count, same order (CDR is positional), same names, same types (including
#     nested types, sequences, bounded sequences, fixed arrays, bounded strings);
#   - the constants: same names, order, types and values, in the expected <Name>_Constants module;
#   - default values: a default written in curb's IDL (@default) must equal the .msg's. A .msg
#     default that curb's IDL does not carry is listed as a note, not a failure: the DDS IDL of
#     rmw carries no defaults by design (curb_msg2idl documents the same), so the wire is the same;
#   - the #include lines: exactly the nested types the .msg/.srv refers to;
#   - the set of files: every .msg/.srv has its .idl, no .idl without a source, and (for a package
#     with a CMakeLists.txt, i.e. idl/curb_msgs) rosidl_generate_interfaces lists exactly the
#     files on disk, so a colcon build of the package has the same interfaces as curb.
# Exit status 0 when everything matches, 1 on any difference (each one printed as FAIL ...),
# 2 when the ROS 2 tools are missing or the arguments are wrong.
import pathlib
import re
import sys
import xml.etree.ElementTree as ET

try:
    from rosidl_adapter.msg import get_idl_type, get_include_file
    from rosidl_adapter.parser import parse_message_file, parse_service_file
    from rosidl_parser import parser as idl_parser
    from rosidl_parser.definition import (
        Array, BasicType, BoundedSequence, BoundedString, BoundedWString, Constant, Message,
        NamedType, NamespacedType, Structure, UnboundedSequence, UnboundedString,
        UnboundedWString)
except ImportError as e:  # a pyenv python3, or python3-rosidl / python3-empy not installed
    print(f'rosidl_parity: cannot import the ROS 2 IDL tools ({e}).\n'
          f'  Run this test with /usr/bin/python3 (is: {sys.executable}) and install python3-rosidl\n'
          f'  python3-lark python3-empy (deploy/install-deps.sh).', file=sys.stderr)
    sys.exit(2)

# The member rosidl (and curb_msg2idl) put into a struct of a definition without fields.
EMPTY_STRUCT_MEMBER = ('structure_needs_at_least_one_member', 'uint8')


class Report:
    def __init__(self):
        self.failures = []
        self.notes = []

    def fail(self, where, what):
        self.failures.append(f'FAIL {where}: {what}')
        print(self.failures[-1])

    def note(self, where, what):
        self.notes.append(f'note {where}: {what}')
        print(self.notes[-1])


# ---- curb's side: the generated IDL through rosidl_parser ----

GUARD_RE = (re.compile(r'^#ifndef\s+(\w+)\s*$'), re.compile(r'^#define\s+(\w+)\s*$'),
            re.compile(r'^#endif\b.*$'))


def strip_include_guard(text, where, report):
    """Blanks curb's include guard (rosidl_parser's grammar supports only #include).

    Only the exact pattern #ifndef G / #define G ... #endif (last directive) is removed, line
    numbers are kept; any other preprocessor directive is left in place so that the parse fails.
    """
    lines = text.split('\n')
    directives = [i for i, line in enumerate(lines)
                  if line.lstrip().startswith('#') and not line.lstrip().startswith('#include')]
    if not directives:
        return text
    ok = len(directives) == 3
    if ok:
        m0 = GUARD_RE[0].match(lines[directives[0]].strip())
        m1 = GUARD_RE[1].match(lines[directives[1]].strip())
        m2 = GUARD_RE[2].match(lines[directives[2]].strip())
        ok = bool(m0 and m1 and m2 and m0.group(1) == m1.group(1) and
                  directives[1] == directives[0] + 1 and
                  all(not line.strip() for line in lines[directives[2] + 1:]))
    if not ok:
        report.fail(where, 'preprocessor directives other than #include and one include guard '
                    f'(lines {", ".join(str(i + 1) for i in directives)}); rosidl_parser cannot '
                    'read them')
        return text
    for i in directives:
        lines[i] = ''
    return '\n'.join(lines)


def collect_typedefs(tree):
    """typedef name -> type, as rosidl_parser.parser.extract_content_from_ast builds it."""
    typedefs = {}
    for typedef_dcl in tree.find_data('typedef_dcl'):
        child = typedef_dcl.children[0]
        abstract_type = idl_parser.get_abstract_type(child.children[0])
        declarator = child.children[1].children[0]
        identifier = idl_parser.get_first_identifier_value(declarator)
        typedefs[identifier] = idl_parser.get_abstract_type_optionally_as_array(
            abstract_type, declarator)
    return typedefs


def parse_curb_idl(path, where, report):
    """Returns (includes, {struct module path + name: Message}, {module path: [Constant]})."""
    text = strip_include_guard(path.read_text(encoding='utf-8'), where, report)
    tree = idl_parser.get_ast_from_idl_string(text)
    includes = []
    for include_directive in tree.find_data('include_directive'):
        child = include_directive.children[0]
        includes.append(next(child.scan_values(idl_parser._find_tokens(None))).value)
    constants = {}
    for const_dcl in tree.find_data('const_dcl'):
        const_type = next(const_dcl.find_data('const_type'))
        value = idl_parser.get_const_expr_value(const_dcl.children[-1])
        constant = Constant(idl_parser.get_child_identifier_value(const_dcl),
                            idl_parser.get_abstract_type_from_const_expr(const_type, value), value)
        modules = tuple(idl_parser.get_module_identifier_values(tree, const_dcl))
        constants.setdefault(modules, []).append(constant)
    typedefs = collect_typedefs(tree)
    structs = {}
    for struct_def in tree.find_data('struct_def'):
        msg = Message(Structure(NamespacedType(
            namespaces=idl_parser.get_module_identifier_values(tree, struct_def),
            name=idl_parser.get_child_identifier_value(struct_def))))
        idl_parser.add_message_members(msg, struct_def)
        idl_parser.resolve_typedefed_names(msg.structure, typedefs)
        nt = msg.structure.namespaced_type
        structs[tuple(nt.namespaces) + (nt.name,)] = msg
    return includes, structs, constants


def render(t):
    """A rosidl_parser type in ROS 2's IDL spelling (the one rosidl_adapter's get_idl_type writes).

    Nested types are expected in the DDS form <pkg>::msg::dds_::<Name>_ and rendered as the ROS
    form <pkg>::msg::<Name>; anything else is rendered as it is, so it cannot compare equal.
    """
    if isinstance(t, BasicType):
        return t.typename
    if isinstance(t, BoundedString):
        return f'string<{t.maximum_size}>'
    if isinstance(t, UnboundedString):
        return 'string'
    if isinstance(t, BoundedWString):
        return f'wstring<{t.maximum_size}>'
    if isinstance(t, UnboundedWString):
        return 'wstring'
    if isinstance(t, NamespacedType):
        ns = list(t.namespaces)
        if len(ns) == 3 and ns[1] == 'msg' and ns[2] == 'dds_' and t.name.endswith('_'):
            return f'{ns[0]}::msg::{t.name[:-1]}'
        return '::'.join(ns + [t.name]) + ' (not the DDS form <pkg>::msg::dds_::<Name>_)'
    if isinstance(t, NamedType):
        return f'{t.name} (unresolved name)'
    if isinstance(t, Array):
        return f'{render(t.value_type)}[{t.size}]'
    if isinstance(t, BoundedSequence):
        return f'sequence<{render(t.value_type)}, {t.maximum_size}>'
    if isinstance(t, UnboundedSequence):
        return f'sequence<{render(t.value_type)}>'
    return f'<unsupported {type(t).__name__}>'


def render_constant_type(t):
    # rosidl_parser types a string constant as string<len(value)>; ROS 2 writes it as 'string'.
    if isinstance(t, (BoundedString, UnboundedString)):
        return 'string'
    if isinstance(t, (BoundedWString, UnboundedWString)):
        return 'wstring'
    return render(t)


# ---- the comparison ----

def normalized_default(field):
    """A .msg default as rosidl_parser reads the @default that rosidl_adapter writes for it."""
    value = field.default_value
    if value is None:
        return None
    if field.type.is_array:  # rosidl_adapter writes array defaults as a string "(a, b, ...)"
        return repr(tuple(value))
    return value


def compare_struct(where, spec, msg, report):
    """spec: rosidl_adapter MessageSpecification; msg: rosidl_parser Message of curb's IDL."""
    expected = [(f.name, get_idl_type(f.type), normalized_default(f)) for f in spec.fields]
    if not expected:
        expected = [EMPTY_STRUCT_MEMBER + (None,)]
    actual = []
    for m in msg.structure.members:
        defaults = m.get_annotation_values('default')
        default = defaults[0].get('value') if defaults and isinstance(defaults[0], dict) else None
        actual.append((m.name, render(m.type), default))
    for i in range(max(len(expected), len(actual))):
        if i >= len(actual):
            report.fail(where, f"field '{expected[i][0]}' (#{i + 1}, {expected[i][1]}) is in the "
                        "interface file but missing from curb's IDL")
            continue
        if i >= len(expected):
            report.fail(where, f"field '{actual[i][0]}' (#{i + 1}, {actual[i][1]}) is in curb's "
                        'IDL but not in the interface file')
            continue
        (e_name, e_type, e_default), (a_name, a_type, a_default) = expected[i], actual[i]
        if e_name != a_name:
            report.fail(where, f"field #{i + 1}: named '{e_name}' in the interface file, "
                        f"'{a_name}' in curb's IDL (order or name differs)")
            continue
        if e_type != a_type:
            report.fail(where, f"field '{e_name}': type '{e_type}' per rosidl_adapter, "
                        f"'{a_type}' in curb's IDL per rosidl_parser")
        if a_default is not None and a_default != e_default:
            report.fail(where, f"field '{e_name}': default {e_default!r} in the interface file, "
                        f"{a_default!r} in curb's IDL")
        elif e_default is not None and a_default is None:
            report.note(where, f"field '{e_name}': default {e_default!r} is not in curb's IDL "
                        '(DDS IDL carries no defaults; same wire type)')


def compare_constants(where, spec, constants, report):
    expected = [(c.name, get_idl_type(c.type), c.value) for c in spec.constants]
    actual = [(c.name, render_constant_type(c.type), c.value) for c in constants]
    for i in range(max(len(expected), len(actual))):
        if i >= len(actual):
            report.fail(where, f"constant '{expected[i][0]}' is in the interface file but missing "
                        "from curb's IDL")
        elif i >= len(expected):
            report.fail(where, f"constant '{actual[i][0]}' is in curb's IDL but not in the "
                        'interface file')
        elif expected[i] != actual[i]:
            e, a = expected[i], actual[i]
            report.fail(where, f"constant #{i + 1}: '{e[1]} {e[0]} = {e[2]!r}' per rosidl_adapter, "
                        f"'{a[1]} {a[0]} = {a[2]!r}' in curb's IDL per rosidl_parser")


def check_interface(pkg, kind, source, idl_file, report):
    where = f'{idl_file} (from {source})'
    name = source.stem
    if kind == 'msg':
        parts = [('', name + '_', parse_message_file(pkg, str(source)))]
    else:
        srv = parse_service_file(pkg, str(source))
        parts = [('Request', name + '_Request_', srv.request),
                 ('Response', name + '_Response_', srv.response)]
    if not idl_file.is_file():
        report.fail(where, "curb's generated IDL is missing (build target curb_msgs_idl; is the "
                    'interface listed in idl/CMakeLists.txt?)')
        return
    try:
        includes, structs, constants = parse_curb_idl(idl_file, where, report)
    except Exception as e:  # a parse error of rosidl_parser's grammar, with its line and column
        report.fail(where, f'rosidl_parser cannot parse it: {type(e).__name__}: {e}')
        return
    module = (pkg, kind, 'dds_')
    expected_structs = {module + (struct,) for _, struct, _ in parts}
    for key in sorted(set(structs) - expected_structs):
        report.fail(where, f"unexpected struct {'::'.join(key)} (expected only "
                    f"{', '.join('::'.join(k) for k in sorted(expected_structs))})")
    expected_const_modules = {module + (struct[:-1] + '_Constants',)
                              for _, struct, spec in parts if spec.constants}
    for key in sorted(set(constants) - expected_const_modules):
        report.fail(where, f"constants in unexpected module {'::'.join(key)}: "
                    f"{', '.join(c.name for c in constants[key])}")
    n_fields = n_consts = 0
    for part, struct, spec in parts:
        pwhere = f'{where} [{part}]' if part else where
        msg = structs.get(module + (struct,))
        if msg is None:
            report.fail(pwhere, f"struct {'::'.join(module + (struct,))} not found")
            continue
        compare_struct(pwhere, spec, msg, report)
        compare_constants(pwhere, spec, constants.get(module + (struct[:-1] + '_Constants',), []),
                          report)
        n_fields += len(spec.fields)
        n_consts += len(spec.constants)
    expected_includes = {get_include_file(f.type) for _, _, spec in parts for f in spec.fields
                         if not f.type.is_primitive_type()}
    expected_includes.discard(f'{pkg}/{kind}/{name}.idl')
    for inc in sorted(expected_includes - set(includes)):
        report.fail(where, f'#include "{inc}" missing (a field refers to that type)')
    for inc in sorted(set(includes) - expected_includes):
        report.fail(where, f'#include "{inc}" refers to a type no field uses')
    print(f'checked {where}: {n_fields} fields, {n_consts} constants')


def check_package(idl_dir, package_dir, report):
    package_xml = package_dir / 'package.xml'
    pkg = ET.parse(package_xml).getroot().findtext('name') if package_xml.is_file() \
        else package_dir.name
    sources = sorted(p for kind in ('msg', 'srv') for p in (package_dir / kind).glob(f'*.{kind}'))
    if not sources:
        report.fail(str(package_dir), 'no .msg or .srv files')
        return 0
    for source in sources:
        kind = source.parent.name
        check_interface(pkg, kind, source, idl_dir / pkg / kind / (source.stem + '.idl'), report)
    # Generated IDL of this package without a source (a renamed or removed interface).
    names = {(s.parent.name, s.stem) for s in sources}
    for kind in ('msg', 'srv'):
        for idl_file in sorted((idl_dir / pkg / kind).glob('*.idl')):
            if (kind, idl_file.stem) not in names:
                report.fail(str(idl_file), f'no {kind}/{idl_file.stem}.{kind} in {package_dir} '
                            '(stale output of a removed interface? delete it and rebuild)')
    # The package's own ROS 2 build (colcon) must generate the same interfaces.
    cmake = package_dir / 'CMakeLists.txt'
    if cmake.is_file():
        m = re.search(r'rosidl_generate_interfaces\s*\((.*?)\)', cmake.read_text(encoding='utf-8'),
                      re.S)
        if not m:
            report.fail(str(cmake), 'no rosidl_generate_interfaces(...) call')
        else:
            listed = set(re.findall(r'"((?:msg|srv|action)/\w+\.(?:msg|srv|action))"', m.group(1)))
            on_disk = {f'{s.parent.name}/{s.name}' for s in sources}
            for f in sorted(on_disk - listed):
                report.fail(str(cmake), f'rosidl_generate_interfaces does not list "{f}": a colcon '
                            'build would lack it')
            for f in sorted(listed - on_disk):
                report.fail(str(cmake), f'rosidl_generate_interfaces lists "{f}", which does not '
                            'exist')
    return len(sources)


def main(argv):
    if len(argv) < 3:
        print('usage: rosidl_parity_test.py IDL_DIR PACKAGE_DIR [PACKAGE_DIR...]', file=sys.stderr)
        return 2
    idl_dir = pathlib.Path(argv[1])
    if not idl_dir.is_dir():
        print(f'rosidl_parity: {idl_dir} does not exist: build curb first '
              '(cmake --build build, or the target curb_msgs_idl)', file=sys.stderr)
        return 1
    report = Report()
    files = sum(check_package(idl_dir, pathlib.Path(d), report) for d in argv[2:])
    failed = len(report.failures)
    print(f'rosidl parity: {files} interface files checked, {failed} differences, '
          f'{len(report.notes)} notes')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
