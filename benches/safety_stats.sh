#!/usr/bin/env bash
# Safety Gym's Goal tasks against safety-gymnasium 1.0.0 in statistics: the lines that
# tests/safety_gym.rs prints (ours over 300 episodes per case against the reference episodes in
# tests/fixtures/gym_safety.json, made by tests/fixtures/make_safety_fixtures.py), with their
# provenance, into benches/results/safety_stats.md.
#
#     bash benches/safety_stats.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out=benches/results/safety_stats.md
lines=$(cargo test --release --test safety_gym -- --nocapture --test-threads 1 \
    goal_tasks_match_safety_gymnasium_in_statistics \
    level_2_charges_vase_contacts_and_sliding_vases_as_safety_gymnasium 2>&1 </dev/null \
    | grep -oE "(Point|Car|Safety[A-Za-z]+Goal2-v0) (level [0-9]|contact_steps|moving_steps|hazard_steps|sliding).*" \
    | grep -E "rewards|costs|goals|steps per episode|deceleration")
generator=$(python3 -c "import json; print(json.load(open('tests/fixtures/gym_safety.json'))['generator'])")
{
    echo "# \`bash benches/safety_stats.sh\`"
    echo
    echo "- commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src tests || echo ' (with uncommitted changes)')"
    echo "- date: $(date -u +%Y-%m-%dT%H:%MZ)"
    echo "- machine: $(uname -sm), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
    echo "- reference: ${generator} (tests/fixtures/gym_safety.json)"
    echo
    echo "Ours ± its standard error over 300 episodes per case; safety-gymnasium's over 30 (the"
    echo "Point; its level-1 random costs over 100), 100 (the Car) or 30 (vase_pushes) episodes."
    echo
    echo '```'
    echo "$lines"
    echo '```'
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
