"""Formats one `sweep bench --json` result as a Markdown table row (ci/bench.sh)."""
import json
import sys

b = json.load(sys.stdin)
law = "rough beta=%g" % b["beta"] if b.get("beta") is not None else "smooth"
print(
    "| %dD | %s | %s | %s | %.3g | %.0f | %.0f | %d | %.1f |"
    % (
        b["dim"],
        "{:,}".format(b["n"]),
        b["r"],
        law,
        b["collisions_per_second"],
        b["bytes_per_particle"],
        b["bytes_per_particle_above_baseline"],
        b["state_bytes_per_particle"],
        b["setup_seconds"],
    )
)
