#!/usr/bin/env python3
"""DeploymentFiles: the deployment files stay in step with the code, since no container engine or
cluster runs here. For deploy/docker/Dockerfile, deploy/docker/compose.yaml, deploy/k8s/*.yaml
and deploy/systemd/curbd.service.in it checks that
  - every program they run exists (curbd, curb, curb_example_planner, fastdds) and every flag they
    pass is one that program accepts (from its own usage text);
  - every installed path they name (/opt/curb/share/curb/..., the systemd unit's prefix paths)
    is a file the install puts there, and every /etc/curb file is in the ConfigMap;
  - the ConfigMap holds verbatim copies of config/curbd.yaml and the Fast DDS profile, and the
    config parses with curbd's own strict reader (curbd --config FILE --help would not: the test
    runs `curb health --config FILE --wait 0`, which loads it before looking for curbd);
  - ROS_DISCOVERY_SERVER names the discovery server's service and port;
  - the runtime stage's packages (install-deps.sh --runtime) provide every shared library curbd
    and curb link (objdump NEEDED, dpkg -S).
usage: deployment_files_test.py SOURCE_DIR BINARY_DIR   (run with /usr/bin/python3)"""
import os
import re
import subprocess
import sys

import yaml

SRC, BIN = sys.argv[1], sys.argv[2]
failures = []


def fail(msg):
    failures.append(msg)


def read(rel):
    with open(os.path.join(SRC, rel)) as f:
        return f.read()


def usage_flags(cmd):
    """The --flags a program's usage text names."""
    r = subprocess.run(cmd, capture_output=True, text=True)
    return set(re.findall(r"(--[a-z][a-z0-9-]*)", r.stdout + r.stderr))


FLAGS = {
    "curbd": usage_flags([f"{BIN}/bin/curbd", "--help"]),
    "curb health": usage_flags([f"{BIN}/bin/curb", "health", "--help"]),
    "curb_example_planner": set(re.findall(r'a == "(--[a-z-]+)"', read("client/examples/standalone/planner.cpp"))),
}
FASTDDS_OPTIONS = set(re.findall(r"^\s+(-[a-z])\s", subprocess.run(["fastdds", "discovery", "-h"], capture_output=True,
                                                                  text=True).stdout, re.M))
INSTALLED = {  # what cmake --install puts under <prefix>/share/curb
    "config": set(os.listdir(os.path.join(SRC, "config"))),
    "models": {"default"},
}


def check_path(path, where, etc_files):
    if path.startswith("/opt/curb/share/curb/"):
        parts = path[len("/opt/curb/share/curb/"):].split("/")
        if parts[0] not in INSTALLED or (len(parts) > 1 and parts[1] not in INSTALLED[parts[0]]):
            fail(f"{where}: {path} is not installed (cmake --install puts config/ and models/default there)")
    elif path.startswith("/etc/curb/"):
        if etc_files is not None and os.path.basename(path) not in etc_files:
            fail(f"{where}: {path} is not in the ConfigMap mounted at /etc/curb")


def check_command(argv, where, etc_files=None):
    """A container or unit command: known program, known flags, installed paths."""
    prog = os.path.basename(argv[0])
    if prog == "fastdds":
        if argv[1:2] != ["discovery"]:
            fail(f"{where}: fastdds {argv[1:2]} is not the discovery server")
        for a in argv[2:]:
            if a.startswith("-") and a not in FASTDDS_OPTIONS:
                fail(f"{where}: fastdds discovery has no option {a}")
        return
    key = "curb health" if prog == "curb" and argv[1:2] == ["health"] else prog
    if key not in FLAGS:
        fail(f"{where}: {' '.join(argv[:2])} is not a program of Curb the image installs")
        return
    for a in argv:
        if a.startswith("--") and a.split("=")[0] not in FLAGS[key]:
            fail(f"{where}: {key} has no flag {a} (its usage: {sorted(FLAGS[key])})")
        if a.startswith("/"):
            check_path(a, where, etc_files)


# ---- Dockerfile ----------------------------------------------------------------------------
docker = read("deploy/docker/Dockerfile")
for m in re.finditer(r"^COPY (?!--from)(\S+) ", docker, re.M):
    if m.group(1) != "." and not os.path.exists(os.path.join(SRC, m.group(1))):
        fail(f"Dockerfile: COPY {m.group(1)}: no such file")
if "install-deps.sh --runtime" not in docker:
    fail("Dockerfile: the runtime stage does not install through deploy/install-deps.sh --runtime")
for line in docker.replace("\\\n", " ").splitlines():
    m = re.match(r"^(?:CMD|HEALTHCHECK .* CMD) (\[.*\])$", line)
    if m:
        check_command(yaml.safe_load(m.group(1)), "Dockerfile")
if "install -m 0755 /build-planner/planner /opt/curb/bin/curb_example_planner" not in docker:
    fail("Dockerfile: the example planner is not installed as curb_example_planner")

# ---- compose ------------------------------------------------------------------------------
compose = yaml.safe_load(read("deploy/docker/compose.yaml"))
ds = compose["services"]["discovery"]["command"]
ds_port = ds[ds.index("-p") + 1]
for name, svc in compose["services"].items():
    check_command(svc["command"], f"compose.yaml: {name}")
    env = (svc.get("environment") or {}).get("ROS_DISCOVERY_SERVER")
    if name != "discovery" and env != f"discovery:{ds_port}":
        fail(f"compose.yaml: {name}: ROS_DISCOVERY_SERVER {env!r} does not name discovery:{ds_port}")

# ---- Kubernetes -----------------------------------------------------------------------------
docs = list(yaml.safe_load_all(read("deploy/k8s/curbd.yaml"))) + list(yaml.safe_load_all(read("deploy/k8s/discovery-server.yaml")))
configmap = next(d for d in docs if d["kind"] == "ConfigMap")
etc_files = set(configmap["data"])
for key, shipped in (("curbd.yaml", "config/curbd.yaml"), ("fastdds_discovery_client.xml", "config/fastdds_discovery_client.xml")):
    if configmap["data"].get(key) != read(shipped):
        fail(f"k8s ConfigMap: {key} differs from {shipped} (run deploy/k8s/sync_configmap.py)")
service = next(d for d in docs if d["kind"] == "Service")
svc_port = service["spec"]["ports"][0]["port"]
for d in docs:
    if d["kind"] != "Deployment":
        continue
    for c in d["spec"]["template"]["spec"]["containers"]:
        where = f"k8s {d['metadata']['name']}"
        check_command(c["command"], where, etc_files)
        for probe in ("readinessProbe", "livenessProbe"):
            if probe in c:
                check_command(c[probe]["exec"]["command"], f"{where} {probe}", etc_files)
        for e in c.get("env", []):
            if e["name"] == "ROS_DISCOVERY_SERVER" and e["value"] != f"{service['metadata']['name']}:{svc_port}":
                fail(f"{where}: ROS_DISCOVERY_SERVER {e['value']!r} does not name the Service")
        if c["command"][0] == "fastdds" and c["command"][c["command"].index("-p") + 1] != str(svc_port):
            fail(f"{where}: the discovery server listens elsewhere than the Service's port {svc_port}")
        if "resources" not in c or "limits" not in c["resources"]:
            fail(f"{where}: no resource limits")

# ---- systemd ------------------------------------------------------------------------------
unit = read("deploy/systemd/curbd.service.in")
m = re.search(r"^ExecStart=(.*)$", unit, re.M)
check_command(m.group(1).replace("@CMAKE_INSTALL_FULL_BINDIR@/", "").split(), "curbd.service.in")
for key in ("Type=notify", "WatchdogSec=", "NoNewPrivileges=yes", "ProtectSystem=strict", "PrivateTmp=yes"):
    if key not in unit:
        fail(f"curbd.service.in: no {key}")

# ---- the ConfigMap's config parses with curbd's reader ----------------------------------------
cfg = os.path.join(BIN, "deployment_files_curbd.yaml")
with open(cfg, "w") as f:
    f.write(configmap["data"]["curbd.yaml"])
r = subprocess.run([f"{BIN}/bin/curb", "health", "--config", cfg, "--partition", "fleet_a", "--profile",
                    os.path.join(SRC, "config/fastdds_loopback.xml"), "--domain", "144", "--wait", "0"],
                   capture_output=True, text=True)
if "no health report" not in r.stderr:
    fail(f"the ConfigMap's curbd.yaml did not load: {r.stderr.strip()}")

# ---- runtime packages cover the shared libraries -----------------------------------------------
deps = read("deploy/install-deps.sh")
runtime = set(re.search(r"RUNTIME_PACKAGES=\((.*?)\)", deps, re.S).group(1).split())
base = {"libc6", "libstdc++6", "libgcc-s1"}
ldconfig = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True).stdout
for prog in ("curbd", "curb"):
    dump = subprocess.run(["objdump", "-p", f"{BIN}/bin/{prog}"], capture_output=True, text=True).stdout
    for lib in re.findall(r"NEEDED\s+(\S+)", dump):
        m = re.search(rf"^\s+{re.escape(lib)} \(.*?\) => (\S+)$", ldconfig, re.M)
        if not m:
            fail(f"{prog}: {lib} not found by ldconfig")
            continue
        pkg = ""
        real = os.path.realpath(m.group(1))
        # Debian 12 is usr-merged: dpkg may know a library under /lib rather than /usr/lib.
        for candidate in (real, real.replace("/usr/lib/", "/lib/", 1), m.group(1)):
            owner = subprocess.run(["dpkg", "-S", candidate], capture_output=True, text=True)
            if owner.returncode == 0:
                pkg = owner.stdout.split(":")[0]
                break
        if pkg not in runtime | base:
            fail(f"{prog}: {lib} comes from package {pkg or '(none)'}, not in install-deps.sh RUNTIME_PACKAGES")

for f in failures:
    print("DeploymentFiles: " + f, file=sys.stderr)
print(f"DeploymentFiles: {'FAILED' if failures else 'OK'} ({len(failures)} problems)")
sys.exit(1 if failures else 0)
