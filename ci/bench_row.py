"""Formats the `sweep bench --json` results of one configuration (repeated
runs: JSON objects one after another) as a Markdown table row (ci/bench.sh): the
fastest run, and the range of rates over the runs."""
import json
import sys

text, runs, at = sys.stdin.read(), [], 0
decoder = json.JSONDecoder()
while text[at:].strip():
    at += len(text[at:]) - len(text[at:].lstrip())
    run, at = decoder.raw_decode(text, at)
    runs.append(run)
b = max(runs, key=lambda r: r["collisions_per_second"])
rates = [r["collisions_per_second"] for r in runs]
law = "rough beta=%g" % b["beta"] if b.get("beta") is not None else "smooth"
print(
    "| %dD | %s | %s | %s | %.3g | %.3g-%.3g | %.0f | %.0f | %d | %.1f |"
    % (
        b["dim"],
        "{:,}".format(b["n"]),
        b["r"],
        law,
        b["collisions_per_second"],
        min(rates),
        max(rates),
        b["bytes_per_particle"],
        b["bytes_per_particle_above_baseline"],
        b["state_bytes_per_particle"],
        b["setup_seconds"],
    )
)
