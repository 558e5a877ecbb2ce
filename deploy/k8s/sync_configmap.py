#!/usr/bin/env python3
"""Rewrites the ConfigMap of deploy/k8s/curbd.yaml with the shipped config/curbd.yaml and
config/fastdds_discovery_client.xml (DeploymentFiles fails while they differ). Keeps everything
else of the file as it is.
usage: deploy/k8s/sync_configmap.py   (from anywhere; run with /usr/bin/python3)"""
import os

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
manifest = os.path.join(root, "deploy", "k8s", "curbd.yaml")
text = open(manifest).read()


def block(key, path):
    body = open(os.path.join(root, path)).read()
    lines = "".join(("    " + l if l.strip() else l) for l in body.splitlines(True))
    return f"  {key}: |\n{lines}"


start = text.index("\ndata:\n") + len("\ndata:\n")
head = text[:start]
tail = text[text.index("---\n", start):]
text = head + block("curbd.yaml", "config/curbd.yaml") + block(
    "fastdds_discovery_client.xml", "config/fastdds_discovery_client.xml") + tail
open(manifest, "w").write(text)
print("deploy/k8s/curbd.yaml: ConfigMap synced")
