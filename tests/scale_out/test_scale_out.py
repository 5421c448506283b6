#!/usr/bin/env python3
"""The scale-out recipes of tools/sae-eval/scale-out, run without Slurm or Kubernetes.

slurm.sh is submitted through a stand-in `sbatch` (first on PATH) that records its arguments and
runs the array's tasks here, one after the other, with the variables Slurm sets, then the
dependent merge job. kubernetes.yaml is read with PyYAML, its structure checked (Indexed
completion, one shard count in all three places, one volume), and its pods' shell commands run
here with JOB_COMPLETION_INDEX set as Kubernetes sets it. In both, the merged results must equal
an unsharded run of the same episodes: the same episodes, each with the same output_hash, and the
same summary figures.

usage: test_scale_out.py BIN_DIR SOURCE_DIR WORK_DIR  (BIN_DIR holds the built sae-eval, sae-sim)
Exit 0 passed, 1 failed, 77 skipped (no PyYAML: tools/setup-debian.sh installs python3-yaml).
"""
import json
import math
import os
import shutil
import subprocess
import sys

try:
    import yaml
except ImportError:
    print("SKIPPED: python3-yaml is absent (tools/setup-debian.sh installs it)")
    sys.exit(77)

BIN, SOURCE, WORK = (os.path.abspath(p) for p in sys.argv[1:4])
SCALE_OUT = os.path.join(SOURCE, "tools", "sae-eval", "scale-out")
# Three episodes of two simulated seconds (about a second of CPU each): three so that shard 0 of 2
# holds seeds 1 and 3 and the merge sees them out of the unsharded order.
TINY = ["--generate", "1", "--seeds", "3", "--strategies", "fe", "--duration-s", "2",
        "--relocalisation-poses", "0", "--navigation-poses", "0", "-j", "1"]
failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAILED: " + what)


def run(command, **kwargs):
    done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, **kwargs)
    return done.returncode, done.stdout


def results(folder):
    """results.jsonl of `folder`: key -> (status, output_hash), the latest line per key."""
    out = {}
    with open(os.path.join(folder, "results.jsonl")) as f:
        for line in f:
            if line.strip():
                r = json.loads(line)
                key = "%s|%s|%s|%s" % (r["world"], r["seed"], r["drift"], r["strategy"])
                out[key] = (r["status"], r.get("summary", {}).get("output_hash"))
    return out


def same_figures(a, b, where=""):
    """sae-eval summaries equal up to the order of a running mean's terms."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_figures(a[k], b[k], where + "." + k) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_figures(x, y, where) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)
    return a == b


def equals_unsharded(merged, label):
    mine, theirs = results(merged), results(UNSHARDED)
    check(len(theirs) == 3, "the unsharded run has its 3 episodes (%d)" % len(theirs))
    check(mine == theirs, label + ": the merged episodes and their output_hash equal the "
          "unsharded run's\n  merged    %s\n  unsharded %s" % (mine, theirs))
    with open(os.path.join(merged, "summary.json")) as f:
        merged_summary = json.load(f)
    with open(os.path.join(UNSHARDED, "summary.json")) as f:
        unsharded_summary = json.load(f)
    check(same_figures(merged_summary, unsharded_summary),
          label + ": the merged summary.json has the unsharded run's figures")


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
SAE_EVAL = os.path.join(BIN, "sae-eval")
UNSHARDED = os.path.join(WORK, "unsharded")
code, text = run([SAE_EVAL] + TINY + ["--out", UNSHARDED])
check(code == 0, "the unsharded run exits 0 (%d):\n%s" % (code, text))

# --- Slurm -----------------------------------------------------------------------------------
FAKE_SBATCH = r'''#!/usr/bin/env python3
# A stand-in for sbatch: records its arguments, prints a job id (--parsable), runs the job here.
import json, os, re, subprocess, sys
state = os.environ["FAKE_SBATCH_STATE"]
calls = os.path.join(state, "calls.jsonl")
ids = os.path.join(state, "finished.json")
args = sys.argv[1:]
finished = json.load(open(ids)) if os.path.exists(ids) else []
job = 1000 + len(finished)
options, k = {}, 0
while k < len(args) and args[k].startswith("--"):
    name, _, value = args[k][2:].partition("=")
    options[name] = value
    k += 1
script, script_args = args[k], args[k + 1:]
with open(calls, "a") as f:
    f.write(json.dumps({"job": job, "options": options, "script": script, "args": script_args}) + "\n")
dependency = options.get("dependency")
if dependency is not None:
    kind, _, on = dependency.partition(":")
    if kind != "afterany" or int(on) not in finished:
        sys.exit("fake sbatch: dependency %s on no finished job" % dependency)
tasks = [None]
if "array" in options:
    first, last = (int(v) for v in re.fullmatch(r"(\d+)-(\d+)", options["array"]).groups())
    tasks = list(range(first, last + 1))
for task in tasks:
    env = dict(os.environ, SLURM_JOB_ID=str(job), SLURM_CPUS_PER_TASK="1")
    output = options.get("output", "slurm-%j.out").replace("%j", str(job)).replace("%A", str(job))
    if task is not None:
        env.update(SLURM_ARRAY_JOB_ID=str(job), SLURM_ARRAY_TASK_ID=str(task),
                   SLURM_ARRAY_TASK_COUNT=str(len(tasks)))
        output = output.replace("%a", str(task))
    with open(output, "w") as log:
        status = subprocess.call([script] + script_args, env=env, stdout=log, stderr=log)
    with open(calls, "a") as f:
        f.write(json.dumps({"job": job, "task": task, "exit": status}) + "\n")
json.dump(finished + [job], open(ids, "w"))
print("%d;cluster" % job)
'''
fake_bin = os.path.join(WORK, "fake-bin")
os.makedirs(fake_bin)
with open(os.path.join(fake_bin, "sbatch"), "w") as f:
    f.write(FAKE_SBATCH)
os.chmod(os.path.join(fake_bin, "sbatch"), 0o755)
state = os.path.join(WORK, "sbatch-state")
os.makedirs(state)
slurm_out = os.path.join(WORK, "slurm-run")
env = dict(os.environ, PATH=fake_bin + os.pathsep + os.environ["PATH"], FAKE_SBATCH_STATE=state,
           SAE_EVAL=SAE_EVAL)
code, text = run([os.path.join(SCALE_OUT, "slurm.sh"), "2", slurm_out] + TINY, env=env, cwd=WORK)
check(code == 0, "slurm.sh submits (%d):\n%s" % (code, text))
check("submitted: shards job 1000 (tasks 0-1" in text and "merge job 1001" in text,
      "slurm.sh names both jobs: " + text)
calls = [json.loads(l) for l in open(os.path.join(state, "calls.jsonl"))]
submissions = [c for c in calls if "options" in c]
tasks = [c for c in calls if "task" in c]
check(len(submissions) == 2, "two sbatch calls: the array and the merge (%d)" % len(submissions))
if len(submissions) == 2:
    array, merge = submissions
    check(array["options"].get("array") == "0-1", "the array is --array=0-1: %s" % array)
    check("parsable" in array["options"] and "parsable" in merge["options"],
          "both submissions are --parsable")
    check(merge["options"].get("dependency") == "afterany:1000",
          "the merge depends on the whole array (afterany:1000): %s" % merge)
    check(array["args"][:2] == ["shard", "2"] and merge["args"][:2] == ["merge", "2"],
          "the tasks are the script's shard and merge steps: %s / %s" % (array["args"], merge["args"]))
check([(t["task"], t["exit"]) for t in tasks] == [(0, 0), (1, 0), (None, 0)],
      "tasks 0 and 1, then the merge, each exit 0: %s" % tasks)
for i in (0, 1):
    check(os.path.exists(os.path.join(slurm_out, "shard-%d" % i, "results.jsonl")),
          "array task %d wrote shard-%d/results.jsonl" % (i, i))
    log = open(os.path.join(slurm_out, "slurm", "shard-%d.out" % i)).read()
    check("episodes in this shard" in log, "shard %d's Slurm log is its sae-eval output" % i)
if os.path.exists(os.path.join(slurm_out, "merged", "results.jsonl")):
    equals_unsharded(os.path.join(slurm_out, "merged"), "Slurm")
else:
    check(False, "the merge job wrote merged/results.jsonl")

# A task of an array with another task count than the submission is refused (exit 2), so that a
# resubmission with another --array never runs shards of another partition.
code, text = run([os.path.join(SCALE_OUT, "slurm.sh"), "shard", "2", slurm_out, SAE_EVAL] + TINY,
                 env=dict(env, SLURM_ARRAY_TASK_ID="0", SLURM_ARRAY_TASK_COUNT="3"))
check(code == 2 and "the array has 3 tasks, the run was submitted for 2 shards" in text,
      "a 3-task array for 2 shards is refused (%d): %s" % (code, text))
code, text = run([os.path.join(SCALE_OUT, "slurm.sh"), "0", slurm_out], env=env)
check(code == 2 and "SHARDS must be a shard count" in text, "0 shards is refused: " + text)

# --- Kubernetes ------------------------------------------------------------------------------
with open(os.path.join(SCALE_OUT, "kubernetes.yaml")) as f:
    documents = [d for d in yaml.safe_load_all(f) if d is not None]
by_name = {(d.get("kind"), d.get("metadata", {}).get("name")): d for d in documents}
check(set(by_name) == {("PersistentVolumeClaim", "sae-eval-results"), ("Job", "sae-eval-shards"),
                       ("Job", "sae-eval-merge")},
      "kubernetes.yaml holds the results claim, the shards Job and the merge Job: %s" % list(by_name))
shards_job = by_name.get(("Job", "sae-eval-shards"), {})
merge_job = by_name.get(("Job", "sae-eval-merge"), {})
claim = by_name.get(("PersistentVolumeClaim", "sae-eval-results"), {})
check(claim.get("spec", {}).get("accessModes") == ["ReadWriteMany"],
      "the results volume is shared by every pod (ReadWriteMany)")
for d in documents:
    check(d.get("apiVersion") in ("v1", "batch/v1"), "apiVersion of %s" % d.get("kind"))
    check(d["metadata"]["labels"].get("step") in ("shards", "merge"),
          "%s is labelled with its step" % d["metadata"]["name"])
check(shards_job["metadata"]["labels"]["step"] == "shards" and
      merge_job["metadata"]["labels"]["step"] == "merge", "the two Jobs are the two steps")


def container(job):
    spec = job["spec"]["template"]["spec"]
    check(spec.get("restartPolicy") == "Never", "%s: restartPolicy Never" % job["metadata"]["name"])
    check(len(spec["containers"]) == 1, "%s: one container" % job["metadata"]["name"])
    check([v["persistentVolumeClaim"]["claimName"] for v in spec["volumes"]] == ["sae-eval-results"],
          "%s mounts the results claim" % job["metadata"]["name"])
    c = spec["containers"][0]
    check(c["command"] == ["/bin/sh", "-c"] and len(c["args"]) == 1,
          "%s runs one shell command" % job["metadata"]["name"])
    check([m["mountPath"] for m in c["volumeMounts"]] == ["/results"],
          "%s mounts it at /results" % job["metadata"]["name"])
    return c, {e["name"]: e["value"] for e in c["env"]}


shard_container, shard_env = container(shards_job)
merge_container, merge_env = container(merge_job)
spec = shards_job["spec"]
check(spec.get("completionMode") == "Indexed", "the shards Job is Indexed")
check(isinstance(spec.get("completions"), int) and spec["completions"] >= 1, "completions is a count")
check(str(spec.get("completions")) == shard_env.get("SAE_EVAL_SHARDS") ==
      merge_env.get("SAE_EVAL_SHARDS"),
      "one shard count: completions %s, SAE_EVAL_SHARDS %s (shards) and %s (merge)" %
      (spec.get("completions"), shard_env.get("SAE_EVAL_SHARDS"), merge_env.get("SAE_EVAL_SHARDS")))
check(spec.get("parallelism", 1) <= spec["completions"], "parallelism at most completions")
check(shard_env.get("SAE_EVAL_OUT") == merge_env.get("SAE_EVAL_OUT") == "/results",
      "both Jobs read and write /results")
check(shard_container["image"] == merge_container["image"], "one image for both steps")
check("JOB_COMPLETION_INDEX" in shard_container["args"][0], "the shard reads JOB_COMPLETION_INDEX")
# The manifest's own arguments must be what sae-eval accepts: parsed by sae-eval, which refuses
# its worlds folder (absent here) only after every argument parsed.
code, text = run([SAE_EVAL] + shard_env["SAE_EVAL_ARGUMENTS"].split() +
                 ["--shard", "0/" + shard_env["SAE_EVAL_SHARDS"], "--out", os.path.join(WORK, "k8s-args")])
check(code == 2 and "/data/maps/ros: no such folder" in text and "unknown argument" not in text,
      "sae-eval parses the manifest's arguments and stops only at the absent worlds (%d): %s" %
      (code, text))

# Its pods' commands, here: two shards of the tiny set, then the merge.
k8s_out = os.path.join(WORK, "k8s-run")
os.makedirs(k8s_out)
pod_env = dict(os.environ, PATH=BIN + os.pathsep + os.environ["PATH"], SAE_EVAL_SHARDS="2",
               SAE_EVAL_ARGUMENTS=" ".join(TINY), SAE_EVAL_OUT=k8s_out)
for index in (0, 1):
    code, text = run(shard_container["command"] + shard_container["args"],
                     env=dict(pod_env, JOB_COMPLETION_INDEX=str(index)))
    check(code == 0, "shard pod %d exits 0 (%d):\n%s" % (index, code, text))
code, text = run(merge_container["command"] + merge_container["args"], env=pod_env)
check(code == 0, "the merge pod exits 0 (%d):\n%s" % (code, text))
if os.path.exists(os.path.join(k8s_out, "merged", "results.jsonl")):
    equals_unsharded(os.path.join(k8s_out, "merged"), "Kubernetes")
else:
    check(False, "the merge pod wrote merged/results.jsonl")
# A shard pod whose sae-eval refuses its arguments fails (so Kubernetes retries or reports it);
# the merge pod refuses a missing shard.
code, text = run(shard_container["command"] + shard_container["args"],
                 env=dict(pod_env, JOB_COMPLETION_INDEX="2"))
check(code == 2, "a pod index beyond the shard count fails with sae-eval's refusal (%d)" % code)
code, text = run(merge_container["command"] + merge_container["args"],
                 env=dict(pod_env, SAE_EVAL_SHARDS="3"))
check(code == 2 and "shard-2/results.jsonl: cannot open" in text,
      "the merge pod refuses a missing shard (%d): %s" % (code, text))

print("%d failures" % len(failures) if failures else "passed")
sys.exit(1 if failures else 0)
