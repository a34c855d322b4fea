#!/usr/bin/env python3
"""Paired A/B timing of two builds of the benchmark, frame by frame.

    python3 bench/pair.py A_BENCH B_BENCH [--scenes water128,game] [--threads 1,2] [--rounds 10]

Starts each build's benchmark in its serve mode (``bench -S scene -t threads``,
bench/bench.c) and steps the same scene in both in turn: a fresh world in each
(with the scene's untimed frames), then its timed frames, one of A and one of
B, the order swapped every frame so that neither build always runs first (the
build that runs first tends to be slower). Both builds see the same spell of a
shared machine within milliseconds, which resolves differences of about half a
per cent in 10 rounds, where separate benchmark runs differ by several per cent.

Prints, per scene and thread count, A's time over B's as the ratio of the sums
and as the median (and quartiles) of the per-frame ratios, and whether the two
builds ended every round with the same state hash. Exits 1 if any hash differs.
Standard library only; Linux or any POSIX system with pipes.
"""
import argparse
import statistics
import subprocess
import sys

# timed frames per round: as many as bench.c times (water256 and the game fewer
# per round here, the rounds make up for it)
FRAMES = {"water128": 12, "water256": 3, "mixed": 8, "sparse": 12, "game": 30}


class Server:
    def __init__(self, exe, scene, threads, level):
        args = [exe, "-S", scene, "-t", str(threads)]
        if level:
            args += ["-l", level]
        self.p = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)

    def ask(self, cmd):
        self.p.stdin.write(cmd + "\n")
        self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise SystemExit(f"pair: the benchmark stopped answering ({cmd})")
        return line.strip()

    def close(self):
        self.p.stdin.close()
        self.p.wait()


def pair(a_exe, b_exe, scene, threads, rounds, level):
    a, b = Server(a_exe, scene, threads, level), Server(b_exe, scene, threads, level)
    ta, tb, ratios, same = 0.0, 0.0, [], True
    try:
        for _ in range(rounds):
            a.ask("new")
            b.ask("new")
            for f in range(FRAMES[scene]):
                if f % 2 == 0:
                    x = float(a.ask("frame"))
                    y = float(b.ask("frame"))
                else:
                    y = float(b.ask("frame"))
                    x = float(a.ask("frame"))
                ta += x
                tb += y
                ratios.append(x / y)
            same &= a.ask("hash") == b.ask("hash")
    finally:
        a.close()
        b.close()
    q = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else [ratios[0]] * 3
    print(f"{scene:9s} {threads:3d} {rounds:6d} {len(ratios):6d} {ta / tb:9.4f} {q[1]:9.4f} {q[0]:9.4f} {q[2]:9.4f}"
          f"  {'same' if same else 'DIFFERENT'}", flush=True)
    return same


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--scenes", default=",".join(FRAMES))
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--level", default=None, help="the game scene's level (bench.c's default otherwise)")
    o = ap.parse_args()
    print(f"A = {o.a}\nB = {o.b}\nA/B wall time per frame, frames alternating (order swapped every frame)\n")
    print(f"{'scene':9s} {'thr':>3s} {'rounds':>6s} {'frames':>6s} {'sum A/B':>9s} {'median':>9s} {'q1':>9s} {'q3':>9s}  hash")
    ok = True
    for scene in o.scenes.split(","):
        if scene not in FRAMES:
            sys.exit(f"pair: unknown scene {scene} (known: {', '.join(FRAMES)})")
        for t in (int(x) for x in o.threads.split(",")):
            ok &= pair(o.a, o.b, scene, t, o.rounds, o.level)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
