"""Does the native training engine give the same bits however it is compiled? (docs/learning.md)

Compiles native/sage.cpp with a small driver (300 steps of the paper's model, batch 8, on
synthetic graphs of 25 nodes and 49 edges made by a fixed integer generator) in three ways and
runs each on the AVX2 and the baseline code path:

- ``shipped``: the flags of native/CMakeLists.txt (-O3 -ffp-contract=off, no -ffast-math);
- ``scalar``: -O0 (nothing vectorised, nothing inlined);
- ``fma``: -O3 -march=native with GCC's default contraction (fused multiply-adds where the CPU
  has them), what the build must not do.

Prints one JSON line: a digest of the trained weights per build and path, ``same_bits`` (all
builds without contraction agree) and ``fma_changes_bits``. Needs g++.

    python scripts/sage_bits.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

NATIVE = Path(__file__).resolve().parent.parent / "native"
BUILDS = {
    "shipped": ["-O3", "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno"],
    "scalar": ["-O0", "-ffp-contract=off"],
    "fma": ["-O3", "-march=native"],
}
DRIVER = r"""
#include "sage.hpp"
#include <cstdio>
#include <cstring>
using namespace antplan::sage;
static unsigned long long s = 88172645463325252ull;
static unsigned next() { s ^= s << 13; s ^= s >> 7; s ^= s << 17; return unsigned(s >> 32); }
static float unit() { return float(next() >> 8) / 16777216.0f; }
int main() {
  Graphs g; g.features = 11; g.node_ptr = {0}; g.edge_ptr = {0};
  for (int i = 0; i < 2400; ++i) {
    for (int k = 0; k < 25 * 11; ++k) g.x.push_back(unit());
    for (int e = 0; e < 49; ++e) { g.src.push_back(next() % 25); g.dst.push_back(next() % 25); }
    g.node_ptr.push_back(g.node_ptr.back() + 25); g.edge_ptr.push_back(g.edge_ptr.back() + 49);
  }
  std::vector<int64_t> order(2400); std::vector<float> y(2400);
  for (int i = 0; i < 2400; ++i) { order[i] = (i * 7) % 2400; y[i] = 2.0f * unit(); }
  for (bool avx2 : {true, false}) {
    Net net({{11, 32, 32, 32}, false, 0.01f}, {}, avx2);
    std::vector<float> p(net.n_params());
    s = 12345; for (float& v : p) v = unit() - 0.5f;
    net.set_params(p.data());
    StepsResult r = net.train_mae(g, order.data(), 2400, y.data(), 8, 0, 300);
    unsigned long long h = 1469598103934665603ull;
    for (float v : net.params()) {
      unsigned b;
      std::memcpy(&b, &v, 4);
      h = (h ^ b) * 1099511628211ull;
    }
    std::printf("%s %016llx %a\n", net.avx2() ? "avx2" : "baseline", h, r.abs_sum);
  }
}
"""


def main() -> int:
    out: dict[str, dict[str, str]] = {}
    with tempfile.TemporaryDirectory(prefix="sage-bits-") as tmp:
        (Path(tmp) / "driver.cpp").write_text(DRIVER)
        for name, flags in BUILDS.items():
            exe = Path(tmp) / name
            cmd = ["g++", "-std=c++17", "-Wno-psabi", *flags, f"-I{NATIVE}"]
            cmd += [str(Path(tmp) / "driver.cpp"), str(NATIVE / "sage.cpp"), "-o", str(exe)]
            subprocess.run(cmd, check=True)
            lines = subprocess.run([exe], check=True, capture_output=True, text=True).stdout
            rows = [line.split() for line in lines.splitlines()]
            out[name] = {path: f"{digest} {loss}" for path, digest, loss in rows}
    plain = {v for name in ("shipped", "scalar") for v in out[name].values()}
    fma = set(out["fma"].values())
    print(json.dumps({**out, "same_bits": len(plain) == 1, "fma_changes_bits": fma != plain}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
