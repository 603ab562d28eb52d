#!/usr/bin/env python3
"""Run the Kubernetes Jobs' containers without Kubernetes, for testing the manifests.

Reads study-job.yaml and merge-job.yaml (PyYAML), checks that they agree (an Indexed Job,
N = completions in both, the same claim and the same /out subPath), then runs the study
container's command once per JOB_COMPLETION_INDEX = 0 … N-1 and the merge container's once,
exactly as written in the YAML (command + args, the env it lists), on this machine:
- `rollgen` on PATH is the binary given with --rollgen;
- the claim is the folder --claim: a volume mount (mountPath, subPath) is CLAIM/subPath,
  and an env value under a mountPath is rewritten to that folder (the commands must take
  their paths from env, which this checks).

  python3 deploy/k8s/run-local.py --rollgen target/release/rollgen --claim /tmp/claim \
      --shards 3 --study studies/terminal_velocity.toml
  (CLAIM/model-specs holds the specs; the outputs go to CLAIM/out/shard_K, CLAIM/out/merged)

--check only checks the manifests. Exits non-zero with the reason on the first failure.
"""

import argparse
import os
import subprocess
import sys
import tempfile

try:
    import yaml
except ImportError:
    sys.exit("run-local.py: PyYAML is needed (apt-get install python3-yaml, or pip install pyyaml)")

HERE = os.path.dirname(os.path.abspath(__file__))


def fail(msg):
    """Stop with a message."""
    sys.exit(f"run-local.py: {msg}")


def load(name):
    """The one document of a manifest, checked to be a batch/v1 Job with one container."""
    path = os.path.join(HERE, name)
    with open(path, encoding="utf-8") as f:
        docs = [d for d in yaml.safe_load_all(f) if d is not None]
    if len(docs) != 1:
        fail(f"{name}: {len(docs)} documents, expected one Job")
    job = docs[0]
    if job.get("apiVersion") != "batch/v1" or job.get("kind") != "Job":
        fail(f"{name}: not a batch/v1 Job")
    pod = job["spec"]["template"]["spec"]
    if pod.get("restartPolicy") not in ("Never", "OnFailure"):
        fail(f"{name}: a Job's restartPolicy must be Never or OnFailure")
    if len(pod["containers"]) != 1:
        fail(f"{name}: expected one container")
    return job


def env_of(container):
    """The container's env as a dict (plain values only)."""
    env = {}
    for e in container.get("env", []):
        if "value" not in e or not isinstance(e["value"], str):
            fail(f"env {e.get('name')}: only string values are supported here")
        env[e["name"]] = e["value"]
    return env


def mounts_of(job, name):
    """mountPath → subPath of the claim, for a Job's container; checks the claim's name."""
    pod = job["spec"]["template"]["spec"]
    claims = {
        v["name"]: v["persistentVolumeClaim"]["claimName"]
        for v in pod.get("volumes", [])
        if "persistentVolumeClaim" in v
    }
    out = {}
    for m in pod["containers"][0].get("volumeMounts", []):
        if m["name"] not in claims:
            fail(f"{name}: mount {m['mountPath']} is not a PersistentVolumeClaim")
        out[m["mountPath"]] = (claims[m["name"]], m.get("subPath", ""))
    return out


def check(study, merge):
    """The two manifests agree with each other and with what the driver can run."""
    spec = study["spec"]
    if spec.get("completionMode") != "Indexed":
        fail("study-job.yaml: completionMode must be Indexed (JOB_COMPLETION_INDEX)")
    n = spec.get("completions")
    if not isinstance(n, int) or n < 1:
        fail("study-job.yaml: completions must be a positive integer")
    p = spec.get("parallelism")
    if not isinstance(p, int) or not 1 <= p <= n:
        fail("study-job.yaml: parallelism must be in 1..completions")
    for name, job in (("study-job.yaml", study), ("merge-job.yaml", merge)):
        c = job["spec"]["template"]["spec"]["containers"][0]
        if env_of(c).get("N") != str(n):
            fail(f"{name}: env N must equal the study Job's completions ({n})")
        if "REGISTRY/" not in c["image"]:
            print(f"run-local.py: note: {name}'s image is {c['image']} (not the placeholder)")
        text = " ".join(c.get("command", []) + c.get("args", []))
        for path in mounts_of(job, name):
            if path in text:
                fail(f"{name}: the command names {path}; give paths through env")
        if "rollgen " not in text:
            fail(f"{name}: the command does not run rollgen")
    sm, mm = mounts_of(study, "study-job.yaml"), mounts_of(merge, "merge-job.yaml")
    if sm.get("/out") is None or sm.get("/out") != mm.get("/out"):
        fail("the two Jobs must mount the same claim and subPath at /out")
    return n


def run(container, mounts, claim, extra, bindir, label):
    """Run a container's command + args on this machine, as the pod would."""
    env = dict(os.environ)
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    for k, v in {**env_of(container), **extra}.items():
        for path, (_, sub) in mounts.items():
            if v == path or v.startswith(path + "/"):
                v = os.path.join(claim, sub) + v[len(path):]
        env[k] = v
    argv = container.get("command", []) + container.get("args", [])
    r = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        fail(f"{label} exited {r.returncode}:\n{r.stdout}{r.stderr}")
    print(f"run-local.py: {label}: ok")


def set_shards(study, merge, n):
    """What a user changes for N shards: completions, parallelism and N in both Jobs."""
    study["spec"]["completions"] = n
    study["spec"]["parallelism"] = min(study["spec"]["parallelism"], n)
    for job in (study, merge):
        for e in job["spec"]["template"]["spec"]["containers"][0]["env"]:
            if e["name"] == "N":
                e["value"] = str(n)


def main():
    """Parse the flags, check the manifests, run the shards, then the merge."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rollgen", help="the rollgen binary")
    ap.add_argument("--claim", help="the folder standing for the PersistentVolumeClaim")
    ap.add_argument("--shards", type=int, help="N (default: the manifests' completions)")
    ap.add_argument("--study", help="STUDY, relative to /study (default: the manifest's)")
    ap.add_argument("--reverse", action="store_true", help="run the indices N-1 … 0")
    ap.add_argument("--check", action="store_true", help="only check the manifests")
    a = ap.parse_args()
    study, merge = load("study-job.yaml"), load("merge-job.yaml")
    if a.shards is not None:
        set_shards(study, merge, a.shards)
    n = check(study, merge)
    if a.check:
        print(f"run-local.py: the manifests agree (N = {n})")
        return
    if not a.rollgen or not a.claim:
        fail("--rollgen and --claim are needed to run the Jobs")
    sc = study["spec"]["template"]["spec"]["containers"][0]
    mc = merge["spec"]["template"]["spec"]["containers"][0]
    if a.study:
        for e in sc["env"]:
            if e["name"] == "STUDY":
                e["value"] = "/study/" + a.study
    with tempfile.TemporaryDirectory() as bindir:
        os.symlink(os.path.abspath(a.rollgen), os.path.join(bindir, "rollgen"))
        indices = range(n - 1, -1, -1) if a.reverse else range(n)
        for i in indices:
            extra = {"JOB_COMPLETION_INDEX": str(i)}
            run(sc, mounts_of(study, "study-job.yaml"), a.claim, extra, bindir, f"study pod {i}")
        run(mc, mounts_of(merge, "merge-job.yaml"), a.claim, {}, bindir, "merge pod")


if __name__ == "__main__":
    main()
