#!/usr/bin/python3
"""Faults (issue #13): pupilxt killed, interrupted, sharing its cache, on a full disk, asked for
more memory than there is.

Run: /usr/bin/python3 tests/faults/test_faults.py BINARY

1. kill -9 after the first, a middle and the last checkpoint write of `simulate --checkpoint` and
   `evaluate --checkpoint`, and after the screening curves, a middle and the last verification
   entry of `rank --cache`: the rerun from what was left gives JSON whose every number is
   bit-identical to an uninterrupted run (compared as in tests/python/test_numbers.py).
2. SIGINT (simulate, rank) and SIGTERM (evaluate) mid-run: exit 130, no --json written, the
   checkpoint intact (it parses, holds the finished bins) and the rerun resumes from it to the
   uninterrupted numbers.
3. Two `rank` processes started together on one empty --cache folder both finish with the numbers
   of a rank run alone.
4. A full file system (a 64 KiB tmpfs filled to the last byte; skipped, with the reason printed,
   where mount is not permitted): --json, --csv, --paper-csv, --save-images (FITS), a checkpoint,
   the rank cache (its verification entries; a screening-curves entry that cannot be written is skipped by design), `pupilxt plot` PNG and SVG and
   `pupilxt report` HTML each fail with one line on stderr and exit 4, and leave no file, partial
   or temporary, in the tmpfs.
5. Requests larger than memory (pupil 1024 px with a propagation grid of 2e9, an image grid of 1e6
   with 1e5 bins, --memory-limit 0.001) and values beyond their ranges are refused before the memory is
   taken: exit 5 (or 2 for a value out of range), one line naming the option, within a second,
   the process never resident above 200 MiB.
6. A shared machine (issue #21), as this user and, when root with runuser, as nobody: symlinks
   planted at a writer's predictable temporary names are not followed; an output that is a device
   (or a link to one) is refused with exit 2 before any work.

Small sizes (16-48 px pupils): the whole test takes about 75 s on two cores.
"""
import glob
import json
import os
import resource
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import test_numbers  # noqa: E402  (one comparison for every "numbers do not move" test)
from test_numbers import compare  # noqa: E402

# rank: the cache files' paths and whether the curves came from the cache differ between a fresh
# and a resumed run by construction; they are bookkeeping, not results.
# simulate's bins_resumed counts the bins read from the checkpoint (bookkeeping of the resume).
test_numbers.IGNORED_KEYS.update({"cache", "cached", "bins_resumed"})

# Runs long enough to be killed between two checkpoint writes (each bin 0.1-0.5 s at two threads
# here: simulate about 2 s, evaluate 3 s, rank 1 s), short enough to rerun several times. A run
# that ends before its signal is reported, never passed silently.
SIMULATE = ["simulate", "--quiet", "--pupil-px", "48", "--realisations", "1800", "--bins", "6", "--seed", "5"]
SIMULATE_BINS = 6
EVALUATE = ["evaluate", "--layout", "0,2,5", "--pinhole", "--quiet", "--pupil-px", "16",
            "--realisations", "96", "--bins", "6", "--seed", "5"]
EVALUATE_BINS = 6
RANK = ["rank", "--beams", "3", "--max-length", "7", "--verify", "2", "--quiet", "--pupil-px", "24",
        "--realisations", "768", "--bins", "4", "--seed", "5"]
RANK_VERIFY, RANK_BINS = 2, 4

PROBLEMS = []


def problem(text):
    PROBLEMS.append(text)
    print("FAIL: " + text, flush=True)


def ok(text):
    print("ok: " + text, flush=True)


def run(command, env, what, expect=0, timeout=300):
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env,
                          timeout=timeout)
    if expect is not None and done.returncode != expect:
        raise SystemExit("%s: exit %d (expected %d): %s" % (what, done.returncode, expect, done.stderr.strip()[-2000:]))
    return done


def bins_in(path):
    """Finished bins in a checkpoint (0 when absent or unreadable at this instant)."""
    try:
        with open(path, encoding="utf-8") as f:
            return len(json.load(f)["bins"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


def same_numbers(what, reference, out):
    if not os.path.exists(out):
        problem("%s: no JSON written" % what)
        return
    count, found = compare(what, reference, out)
    for line in found[:10]:
        problem(line)
    if not found:
        ok("%s: %d numbers bit-identical to the uninterrupted run" % (what, count))


def stop_when(command, env, reached, sig, what, limit=120):
    """Starts `command`, sends `sig` as soon as reached() holds; (returncode, stderr, sent)."""
    job = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + limit
    sent = False
    while job.poll() is None and time.time() < deadline:
        if reached():
            job.send_signal(sig)
            sent = True
            break
        time.sleep(0.002)
    try:
        _, stderr = job.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        job.kill()
        _, stderr = job.communicate()
        problem("%s: still running 60 s after signal %d" % (what, sig))
    if not sent and job.returncode != 0:
        problem("%s: ended with exit %d before the signal: %s" % (what, job.returncode, stderr.strip()[-500:]))
    return job.returncode, stderr, sent


def temporaries(folder):
    return sorted(p for p in glob.glob(os.path.join(folder, "**", "*"), recursive=True) if ".tmp." in os.path.basename(p))


# ---------------------------------------------------------------- 1. kill -9 and resume
def kill_and_resume(binary, scratch, env, name, arguments, state_file, stages):
    """stages: (label, reached(state)) where state is the folder/file the run leaves behind."""
    reference = os.path.join(scratch, name + "-reference.json")
    fresh = os.path.join(scratch, name + "-reference-cache")
    run([binary] + with_state(arguments, fresh, None) + ["--json", reference], env, name + " uninterrupted")
    for label, reached in stages:
        state = os.path.join(scratch, "%s-kill-%s" % (name, label.replace(" ", "-")))
        killed_json = state + "-killed.json"
        command = [binary] + with_state(arguments, state, state_file) + ["--json", killed_json]
        rc, _, sent = stop_when(command, env, lambda: reached(state), signal.SIGKILL, "%s kill %s" % (name, label))
        if sent and rc == -signal.SIGKILL:
            how = "killed"
            if os.path.exists(killed_json):
                # The kill landed after the output's rename: that output must be the whole result.
                how = "killed after its --json was in place"
                same_numbers("%s: the --json of the run killed %s" % (name, label), reference, killed_json)
        elif rc == 0:
            how = "finished before the kill landed (rerun from its complete state)"
        else:
            problem("%s kill %s: exit %s" % (name, label, rc))
            continue
        left = temporaries(os.path.dirname(state))
        resumed = state + "-resumed.json"
        run([binary] + with_state(arguments, state, state_file) + ["--json", resumed], env,
            "%s rerun after the kill %s" % (name, label))
        same_numbers("%s killed -9 %s (%s%s), rerun" % (name, label, how,
                                                         ", %d temporary file(s) of the killed write ignored" % len(left)
                                                         if left else ""), reference, resumed)
        for path in left:  # a kill -9 during a write can leave its temporary file; nothing reads it
            if os.path.isdir(path):
                continue
            os.remove(path)


def with_state(arguments, state, state_file):
    """The run's checkpoint or cache at `state` (rank: a folder; the others: a file)."""
    if arguments[0] == "rank":
        return arguments + ["--cache", state]
    return arguments + (["--checkpoint", state] if state_file else [])


def checkpoint_stages(suffix, bins):
    middle = (bins + 1) // 2
    return [("after the first checkpoint", lambda s: bins_in(s + suffix) >= 1),
            ("after checkpoint %d of %d" % (middle, bins), lambda s: bins_in(s + suffix) >= middle),
            ("after the last checkpoint", lambda s: bins_in(s + suffix) >= bins)]


def verify_entries(folder):
    return sorted(glob.glob(os.path.join(folder, "verify-*.json.c0")), key=os.path.getmtime)


def rank_stages():
    def curves(folder):
        return bool(glob.glob(os.path.join(folder, "curves-*.json")))

    def middle(folder):
        entries = verify_entries(folder)
        return bool(entries) and bins_in(entries[0]) >= RANK_BINS // 2

    def last(folder):
        entries = verify_entries(folder)
        return len(entries) == RANK_VERIFY and bins_in(entries[-1]) >= RANK_BINS

    return [("after the screening curves", curves), ("in the first verification", middle),
            ("after the last verification entry", last)]


# ---------------------------------------------------------------- 2. SIGINT and SIGTERM
def interrupt(binary, scratch, env, name, arguments, sig, checkpoint_of):
    reference = os.path.join(scratch, name + "-reference.json")  # written by kill_and_resume
    state = os.path.join(scratch, "%s-signal-%d" % (name, sig))
    out = state + ".json"
    command = [binary] + with_state(arguments, state, True) + ["--json", out]
    rc, stderr, sent = stop_when(command, env, lambda: bins_in(checkpoint_of(state)) >= 1, sig,
                                 "%s signal %d" % (name, sig))
    signame = signal.Signals(sig).name
    if not sent:
        problem("%s: finished before %s could be sent (make the run longer)" % (name, signame))
        return
    lines = stderr.strip().splitlines()
    finished = bins_in(checkpoint_of(state))
    if rc != 130:
        problem("%s %s: exit %s, expected 130 (%s)" % (name, signame, rc, stderr.strip()[-300:]))
    elif len(lines) != 1 or "interrupted" not in lines[0]:
        problem("%s %s: stderr is not one line saying 'interrupted': %r" % (name, signame, stderr))
    elif os.path.exists(out):
        problem("%s %s: --json was written" % (name, signame))
    elif finished < 1:
        problem("%s %s: the checkpoint %s is not intact (no finished bins)" % (name, signame, checkpoint_of(state)))
    else:
        ok("%s %s: exit 130, '%s', no --json, checkpoint intact (%d bins)" % (name, signame, lines[0], finished))
    resumed = state + "-resumed.json"
    run([binary] + with_state(arguments, state, True) + ["--json", resumed], env, "%s rerun after %s" % (name, signame))
    same_numbers("%s resumed after %s" % (name, signame), reference, resumed)


# ---------------------------------------------------------------- 3. two ranks, one cache
def shared_cache(binary, scratch, env):
    reference = os.path.join(scratch, "rank-reference.json")
    cache = os.path.join(scratch, "shared-cache")
    outs = [os.path.join(scratch, "rank-shared-%d.json" % k) for k in (1, 2)]
    jobs = [subprocess.Popen([binary] + RANK + ["--cache", cache, "--json", out], stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True, env=env) for out in outs]
    for k, job in enumerate(jobs, 1):
        _, stderr = job.communicate(timeout=300)
        if job.returncode != 0:
            problem("rank %d of 2 sharing one cache: exit %d: %s" % (k, job.returncode, stderr.strip()[-500:]))
    for k, out in enumerate(outs, 1):
        same_numbers("rank %d of 2 started together on one --cache" % k, reference, out)
    left = temporaries(cache)
    if left:
        problem("two ranks on one cache left temporary files: %s" % left)


# ---------------------------------------------------------------- 4. a full file system
def mount_full_tmpfs(folder):
    """A 64 KiB tmpfs at `folder`, filled to the last byte by `filler`; None, or why not."""
    if os.geteuid() != 0:
        return "not root (mount needs CAP_SYS_ADMIN)"
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", folder], capture_output=True, text=True)
    if done.returncode != 0:
        return "mount -t tmpfs failed: " + (done.stderr.strip() or "exit %d" % done.returncode)
    try:
        with open(os.path.join(folder, "filler"), "wb", buffering=0) as f:
            while True:
                f.write(b"\0" * 512)
    except OSError:
        pass
    return None


def full_disk(binary, scratch, env):
    tmpfs = os.path.join(scratch, "full")
    os.makedirs(tmpfs)
    why = mount_full_tmpfs(tmpfs)
    if why:
        print("skipped: the full-disk tests (%s)" % why, flush=True)
        return
    try:
        full_disk_cases(binary, scratch, tmpfs, env)
    finally:
        subprocess.run(["umount", tmpfs], capture_output=True)


def full_disk_cases(binary, scratch, tmpfs, env):
    small = ["--pupil-px", "16", "--realisations", "8", "--bins", "2", "--seed", "5"]
    inputs = os.path.join(scratch, "inputs")
    os.makedirs(inputs)
    evaluate_json = os.path.join(inputs, "evaluate.json")
    rank_json = os.path.join(inputs, "rank.json")
    run([binary, "evaluate", "--layout", "0,2,5", "--quiet", "--json", evaluate_json] + small, env, "evaluate input")
    # A complete cache of RANK outside the tmpfs (rank --json reads it; its curves are copied
    # into the tmpfs for the verification case).
    rank_cache = os.path.join(inputs, "rank-cache")
    run([binary] + RANK + ["--cache", rank_cache, "--json", rank_json], env, "rank input")
    out_elsewhere = os.path.join(scratch, "not-written.json")
    cases = [
        ("simulate --json", ["simulate", "--quiet", "--json", os.path.join(tmpfs, "s.json")] + small, None),
        ("simulate --csv", ["simulate", "--quiet", "--csv", os.path.join(tmpfs, "s.csv"), "--json", out_elsewhere] + small,
         out_elsewhere),
        ("simulate --paper-csv", ["simulate", "--quiet", "--paper-csv", os.path.join(tmpfs, "p.csv")] + small, None),
        ("simulate --save-images (FITS)", ["simulate", "--quiet", "--save-images", os.path.join(tmpfs, "images"),
                                           "--json", out_elsewhere] + small, out_elsewhere),
        ("evaluate --save-images (FITS)", ["evaluate", "--layout", "0,2,5", "--quiet", "--save-images",
                                           os.path.join(tmpfs, "images")] + small, None),
        ("simulate --checkpoint", ["simulate", "--quiet", "--checkpoint", os.path.join(tmpfs, "s.ckpt"),
                                   "--json", out_elsewhere] + small, out_elsewhere),
        ("evaluate --checkpoint", ["evaluate", "--layout", "0,2,5", "--quiet", "--checkpoint",
                                   os.path.join(tmpfs, "e.ckpt"), "--json", out_elsewhere] + small, out_elsewhere),
        ("evaluate --json", ["evaluate", "--layout", "0,2,5", "--quiet", "--json", os.path.join(tmpfs, "e.json")] + small,
         None),
        # The screening curves' cache write is skipped when it fails (src/rank/screening.cpp: "an
        # unwritable cache costs time, never a result"); the verification entry's then fails.
        ("rank --cache (curves skipped, verification entry)", RANK + ["--cache", os.path.join(tmpfs, "cache"), "--json", out_elsewhere],
         out_elsewhere),
        ("rank --json", RANK + ["--cache", rank_cache, "--json", os.path.join(tmpfs, "r.json")], None),
        ("plot PNG", ["plot", "evaluate", evaluate_json, "-o", os.path.join(tmpfs, "e.png")], None),
        ("plot SVG", ["plot", "layout", evaluate_json, "-o", os.path.join(tmpfs, "e.svg")], None),
        ("report HTML", ["report", rank_json, "-o", os.path.join(tmpfs, "r.html")], None),
    ]
    for what, arguments, elsewhere in cases:
        before = set(os.listdir(tmpfs))
        done = subprocess.run([binary] + arguments, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              env=env, timeout=120)
        lines = done.stderr.strip().splitlines()
        after = sorted(set(os.listdir(tmpfs)) - before)
        if what.startswith("rank --cache"):
            # rank creates the --cache folder it was given before any work (docs/evaluate.md): an
            # empty folder of that name is what was asked for, not a partial output.
            after = [n for n in after if not (n == "cache" and not os.listdir(os.path.join(tmpfs, n)))]
        wrong = []
        if done.returncode != 4:
            wrong.append("exit %d, expected 4" % done.returncode)
        if len(lines) != 1 or "error" not in lines[0]:
            wrong.append("stderr is not one error line: %r" % done.stderr[-400:])
        elif len(set(lines[0].split("; "))) != len(lines[0].split("; ")):
            wrong.append("the error line says a part twice: %r" % lines[0])  # cfitsio's stacked messages
        if after:
            wrong.append("left %s in the full file system" % after)
        if elsewhere and os.path.exists(elsewhere):
            wrong.append("wrote %s although another output failed" % elsewhere)
            os.remove(elsewhere)
        if wrong:
            problem("full disk, %s: %s" % (what, "; ".join(wrong)))
        else:
            ok("full disk, %s: exit 4, '%s', nothing left" % (what, lines[0]))
        for name in after:  # the next case starts from the same full tmpfs
            path = os.path.join(tmpfs, name)
            subprocess.run(["rm", "-rf", path])
    verification_on_full_disk(binary, scratch, tmpfs, rank_cache, env)


def verification_on_full_disk(binary, scratch, tmpfs, rank_cache, env):
    """rank with its screening curves already in a cache on the full tmpfs: the verification entry
    cannot be written (exit 4); the curves stay intact, nothing else is left."""
    filler = os.path.join(tmpfs, "filler")
    cache = os.path.join(tmpfs, "cache-with-curves")
    curves = glob.glob(os.path.join(rank_cache, "curves-*.json"))
    size = sum(os.path.getsize(c) for c in curves)
    # Room for the curves: the filler shrinks by their size (+ a page each), then fills again.
    os.truncate(filler, max(0, os.path.getsize(filler) - size - 4096 * (len(curves) + 1)))
    os.makedirs(cache)
    for c in curves:
        with open(c, "rb") as f, open(os.path.join(cache, os.path.basename(c)), "wb") as g:
            g.write(f.read())
    try:
        with open(filler, "ab", buffering=0) as f:
            while True:
                f.write(b"\0" * 512)
    except OSError:
        pass
    before = sorted(os.listdir(cache))
    out = os.path.join(scratch, "not-written-rank.json")
    done = subprocess.run([binary] + RANK + ["--cache", cache, "--json", out], stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True, env=env, timeout=120)
    lines = done.stderr.strip().splitlines()
    wrong = []
    if done.returncode != 4:
        wrong.append("exit %d, expected 4" % done.returncode)
    if len(lines) != 1 or "error" not in lines[0]:
        wrong.append("stderr is not one error line: %r" % done.stderr[-400:])
    if sorted(os.listdir(cache)) != before:
        wrong.append("the cache holds %s, before %s" % (sorted(os.listdir(cache)), before))
    if os.path.exists(out):
        wrong.append("--json was written")
    if wrong:
        problem("full disk, rank --cache (verification entry): %s" % "; ".join(wrong))
    else:
        ok("full disk, rank --cache (verification entry): exit 4, '%s', the cached curves untouched" % lines[0])


# ---------------------------------------------------------------- 6. a shared machine (issue #21)
def as_user(user, command):
    """`command` as `user` (None: as this process) through runuser."""
    return command if user is None else ["runuser", "-u", user, "--"] + command


def shared_machine_users():
    """This process's user, and nobody when this process may switch to it; why nobody is skipped."""
    if os.geteuid() != 0:
        return [None], "not root (runuser needs root)"
    if not shutil.which("runuser"):
        return [None], "runuser is missing"
    return [None, "nobody"], None


def shared_machine(binary, env):
    """In a world-writable sticky folder (like /tmp), as this user and as nobody: symlinks planted at
    the predictable temporary names of the writer's pid (NAME.tmp.<pid>.<n>, the names before issue
    #21) are not followed, and an output that is a device (or a link to one) is refused with exit 2
    before any work, the device untouched."""
    users, why = shared_machine_users()
    if why:
        print("skipped: the shared-folder cases as nobody (%s)" % why, flush=True)
    small = ["--pupil-px", "16", "--realisations", "8", "--bins", "2", "--quiet"]
    shared = tempfile.mkdtemp(prefix="pupilxt-shared-", dir="/tmp")
    try:
        os.chmod(shared, 0o1777)
        # nobody runs a copy in the shared folder: the checkout may sit where nobody cannot reach it
        # (a mktemp -d folder is 0700), which is not what these cases test.
        nobody_binary = os.path.join(shared, "pupilxt")
        shutil.copy2(binary, nobody_binary)
        os.chmod(nobody_binary, 0o755)
        victim = os.path.join(shared, "victim")
        with open(victim, "w") as f:
            f.write("precious")
        os.chmod(victim, 0o666)  # writable by every account: only following the link could change it
        os.symlink("/dev/null", os.path.join(shared, "to-null"))
        for user in users:
            who = user or "this user"
            out = "o-%s.json" % (user or "self")
            # exec keeps the shell's pid, so $$ is pupilxt's pid.
            plant = 'for n in 0 1 2 3; do ln -s victim %s.tmp.$$.$n; done; exec "$0" "$@"' % out
            program = nobody_binary if user else binary
            done = subprocess.run(as_user(user, ["sh", "-c", plant, program, "simulate", "--json", out] + small),
                                  cwd=shared, env=env, capture_output=True, text=True, timeout=120)
            with open(victim) as f:
                kept = f.read() == "precious"
            regular = os.path.isfile(os.path.join(shared, out)) and not os.path.islink(os.path.join(shared, out))
            if done.returncode != 0 or not kept or not regular:
                problem("shared folder, %s: planted symlinks: exit %d, victim %s, %s %s: %s" % (
                    who, done.returncode, "kept" if kept else "OVERWRITTEN", out, "regular" if regular else "not regular",
                    done.stderr.strip()[-300:]))
            else:
                ok("shared folder, %s: symlinks at the pid's temporary names not followed" % who)
            # A link to /dev/null for this user; /dev/null itself only for nobody, who could not
            # replace it even if the check regressed.
            device = "/dev/null" if user else os.path.join(shared, "to-null")
            done = subprocess.run(as_user(user, [program, "simulate", "--json", device] + small), cwd=shared, env=env,
                                  capture_output=True, text=True, timeout=120)
            lines = done.stderr.strip().splitlines()
            if done.returncode != 2 or len(lines) != 1 or "--json" not in lines[0] or not stat.S_ISCHR(os.stat("/dev/null").st_mode):
                problem("shared folder, %s: --json %s: exit %d: %r" % (who, device, done.returncode, done.stderr[-300:]))
            else:
                ok("shared folder, %s: --json %s refused: '%s'" % (who, device, lines[0]))
    finally:
        subprocess.run(["rm", "-rf", shared])


# ---------------------------------------------------------------- 5. more than the memory
def too_large(binary, env):
    base = ["--quiet", "--seed", "5"]
    # Each really exceeds the memory (the estimate of engine::make_engine: the workspaces, the
    # propagation grid, every bin's sums). An image grid of 1e6 alone (about 1 GiB at 1024 px) or
    # 1e9 realisations in 1e5 bins of a small run fit, and are long runs, not refusals.
    # The library names the key (propagation_grid); the command line says the flag typed.
    cases = [
        ("pupil 1024 px, propagation grid 2e9", ["simulate", "--pupil-px", "1024", "--propagation-grid", "2000000000"],
         (5,), ["--propagation-grid"]),
        ("pupil 1024 px, image grid 1e6, 1e5 realisations in 1e5 bins",
         ["simulate", "--pupil-px", "1024", "--image-grid", "1000000", "--realisations", "100000", "--bins", "100000"],
         (5,), ["memory"]),
        ("evaluate, image grid 1e6, 1e5 realisations in 1e5 bins",
         ["evaluate", "--layout", "0,2,5", "--pupil-px", "16", "--image-grid", "1000000", "--realisations", "100000",
          "--bins", "100000"], (5,), ["memory"]),
        ("--memory-limit 0.001", ["evaluate", "--layout", "0,2,5", "--pupil-px", "16", "--realisations", "8",
                                  "--bins", "2", "--memory-limit", "0.001"], (5,), ["memory"]),
        ("propagation grid beyond its range", ["simulate", "--propagation-grid", "3000000000"], (2,),
         ["--propagation-grid"]),
        ("image grid beyond its range", ["simulate", "--image-grid", "2000000"], (2,), ["--image-grid"]),
        ("realisations beyond their range", ["evaluate", "--layout", "0,2,5", "--realisations", "2000000000"], (2,),
         ["--realisations"]),
        ("bins beyond their range", ["evaluate", "--layout", "0,2,5", "--bins", "200000"], (2,), ["--bins"]),
    ]
    for what, arguments, statuses, names in cases:
        t0 = time.time()
        job = subprocess.Popen([binary] + arguments + base, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, env=env)
        try:
            _, stderr = job.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            job.kill()
            job.communicate()
            problem("memory, %s: still running after 20 s (not refused)" % what)
            continue
        seconds = time.time() - t0
        lines = stderr.strip().splitlines()
        wrong = []
        if job.returncode not in statuses:
            wrong.append("exit %d, expected %s" % (job.returncode, " or ".join(map(str, statuses))))
        if len(lines) != 1 or not any(n in lines[0] for n in names):
            wrong.append("stderr is not one line naming %s: %r" % (" or ".join(names), stderr[-400:]))
        if seconds > 1.0:
            wrong.append("took %.2f s" % seconds)
        if wrong:
            problem("memory, %s: %s" % (what, "; ".join(wrong)))
        else:
            ok("memory, %s: exit %d in %.2f s, '%s'" % (what, job.returncode, seconds, lines[0]))
    # The largest resident set of any child so far (every child of this test is small unless a
    # refused run allocated first).
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    if peak_mib > 200:
        problem("memory: a child process was resident at %.0f MiB" % peak_mib)
    else:
        ok("memory: no child process resident above %.0f MiB" % peak_mib)


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: test_faults.py BINARY")
    binary = os.path.abspath(sys.argv[1])
    env = dict(os.environ, OMP_NUM_THREADS="2")
    env.pop("PUPILXT_CACHE", None)
    t0 = time.time()
    with tempfile.TemporaryDirectory(prefix="pupilxt-faults-") as scratch:
        too_large(binary, env)  # first: the peak resident set is then that of these runs alone
        kill_and_resume(binary, scratch, env, "simulate", SIMULATE, True, checkpoint_stages("", SIMULATE_BINS))
        kill_and_resume(binary, scratch, env, "evaluate", EVALUATE, True, checkpoint_stages(".c0", EVALUATE_BINS))
        kill_and_resume(binary, scratch, env, "rank", RANK, True, rank_stages())
        interrupt(binary, scratch, env, "simulate", SIMULATE, signal.SIGINT, lambda s: s)
        interrupt(binary, scratch, env, "evaluate", EVALUATE, signal.SIGTERM, lambda s: s + ".c0")
        interrupt(binary, scratch, env, "rank", RANK, signal.SIGINT,
                  lambda s: (verify_entries(s) or [os.path.join(s, "none")])[0])
        shared_cache(binary, scratch, env)
        full_disk(binary, scratch, env)
        shared_machine(binary, env)
    print("%d problems, %.0f s" % (len(PROBLEMS), time.time() - t0))
    if PROBLEMS:
        print("FAILED")
        return 1
    print("ok: faults")
    return 0


if __name__ == "__main__":
    sys.exit(main())
