#!/usr/bin/env bash
# Several experiments against several simulations (the paper's Figs. 9-10): three demsim runs from
# the same settled bed with friction 0, 0.2 and 0.5; experiments made from a vibrating frame of the
# mu 0.2 run and of the mu 0 run. compare --exp A --exp B --sim 'sim_mu*.h5' ranks the simulations
# per experiment, draws the Fig. 9 layout with legends from each run's protocol, writes every pair's
# own report, and puts each experiment's source run among the indistinguishable-from-best.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail() { echo "FAIL: $*"; exit 1; }
common="--set particles.count=600 --set container.diameter=0.0207 --set material.stiffness_scale=0.001
  --set vibration.amplitude=0.0003 --set output.every_periods=4 --set relax.max_time=0.2 --set seed=4 --threads 1 -q"
"$BIN/demsim" run $common --set vibration.periods=0 -o bed.h5 || fail "demsim: settled bed"
for mu in 0 0.2 0.5; do
  "$BIN/demsim" run $common --set vibration.periods=40 --set material.friction=$mu --initial bed.h5 -o "sim_mu$mu.h5" ||
    fail "demsim mu $mu"
done
"$BIN/gx-convert" sim_mu0.2.h5 --frame 7 -o exp_a.h5 -q && "$BIN/gx-convert" sim_mu0.h5 --frame 9 -o exp_b.h5 -q || fail "gx-convert"
"$BIN/compare" --exp exp_a.h5 --exp exp_b.h5 --sim 'sim_mu*.h5' -o out --bootstrap 100 --permutations 100 \
  > out.txt 2> err.txt || fail "compare: exit $?: $(tail -2 err.txt)"
cat out.txt
grep -q "2 experiment(s) x 3 simulation(s): 6 of 6 pairs matched" out.txt || fail "summary: $(head -1 out.txt)"
for e in a b; do
  [ -s "out/fig9_exp_$e.png" ] && [ -s "out/fig9_exp_$e.pdf" ] && [ -s "out/fig9_exp_$e.gp" ] || fail "Fig. 9 of exp_$e missing"
  grep -q "mu 0.2, A 0.13d" "out/fig9_exp_$e.gp" && grep -q "mu 0.5, A 0.13d" "out/fig9_exp_$e.gp" || fail "legends of exp_$e"
done
[ "$(ls -d out/pairs/*/ | wc -l)" -eq 6 ] || fail "pair folders: $(ls out/pairs)"
for d in out/pairs/*/; do [ -s "$d/report.json" ] && [ -s "$d/report.md" ] || fail "pair report in $d"; done
/usr/bin/python3 - <<'PY' || exit 1
import json
r = json.load(open("out/report.json"))
assert len(r["pairs"]) == 6 and all(p["compared"] for p in r["pairs"]), [p.get("compared") for p in r["pairs"]]
for p in r["pairs"]:
    d = p["matched"][0]["distances"]["w1_s6"]
    for k in ("value", "ci_lo", "ci_hi", "p_value", "null_q95"): assert k in d, (k, d)
    assert d["ci_lo"] <= d["value"] <= d["ci_hi"], d
    assert p["exp"] and p["sim"] and p["folder"], p
src = {"exp_a.h5": "sim_mu0.2.h5", "exp_b.h5": "sim_mu0.h5"}
assert [x["exp"] for x in r["ranking"]] == ["exp_a.h5", "exp_b.h5"], [x["exp"] for x in r["ranking"]]
for x in r["ranking"]:
    for name in ("w1_s6", "ks_s6", "js_q6w4", "energy_q6w4"):
        v = [row["value"] for row in x["by"][name]]
        assert len(v) == 3 and v == sorted(v), (name, v)
    assert src[x["exp"]] in x["best_fit"]["indistinguishable"], (x["exp"], x["best_fit"])
    assert x["by"]["w1_s6"][0]["sim"] == src[x["exp"]], (x["exp"], x["by"]["w1_s6"][0])
print("ranking:", [(x["exp"], x["best_fit"]["sim"], x["best_fit"]["indistinguishable"]) for x in r["ranking"]])
PY
# A simulation that cannot match: reported, exit 4 (unless --allow-outside), the others still compared.
"$BIN/demsim" run $common --set vibration.periods=4 --initial bed.h5 -o short.h5 || fail "demsim short"
rc=0; "$BIN/compare" --exp exp_a.h5 --sim sim_mu0.2.h5 --sim short.h5 -o out2 --bootstrap 20 --permutations 20 --no-figures \
  > out2.txt 2> err2.txt || rc=$?
[ $rc -eq 4 ] || fail "an unmatched pair: exit $rc, not 4"
grep -q "1 of 2 pairs matched" out2.txt && grep -q "no match: short.h5" out2.txt || fail "summary: $(cat out2.txt)"
/usr/bin/python3 -c "
import json; r = json.load(open('out2/report.json'))
u = r['ranking'][0]['unmatched']; assert len(u) == 1 and u[0]['sim'] == 'short.h5' and 'not reached' in u[0]['reason'], u" ||
  fail "unmatched pair in report.json"
echo "compare_several: 2 experiments x 3 simulations ranked, Fig. 9 layouts, source runs among the best"
