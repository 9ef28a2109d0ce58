#!/bin/sh
# Prints a scene JSON: the paper's room (the built-in scene's room, paper,
# source and estimator; keep in step with host/scene/defaults.c, builtin_json)
# with N floor detectors (z = 0, normal +z) at the centres of the first N
# cells of a ceil(sqrt(N)) x ceil(sqrt(N)) grid, row by row (N = 9: 3 x 3,
# N = 4096: 64 x 64).  Anything else is changed with polmc's --set.
#
#   tests/lib/grid_scene.sh N > scene.json
set -eu
n=${1:?usage: grid_scene.sh N}
case $n in
    ''|*[!0-9]*) echo "grid_scene.sh: N must be a positive integer" >&2; exit 2 ;;
esac
[ "$n" -ge 1 ] || { echo "grid_scene.sh: N must be >= 1" >&2; exit 2; }
awk -v n="$n" 'BEGIN {
    side = 1
    while (side * side < n) side++
    print "{"
    print "  \"room\": {\"size\": [1, 1, 1]},"
    print "  \"materials\": {"
    print "    \"paper\": {\"diffuse_reflectance\": 0.5, \"specular_fraction\": 0.6,"
    print "              \"ior\": 1.5, \"specular_model\": \"fresnel\"}"
    print "  },"
    print "  \"faces\": {\"wall_x0\": \"paper\", \"wall_x1\": \"paper\", \"wall_y0\": \"paper\","
    print "            \"wall_y1\": \"paper\", \"floor\": \"paper\", \"ceiling\": \"paper\"},"
    print "  \"source\": {\"center\": [0.5, 0.5, 1], \"radius\": 0.05, \"flux\": 1, \"absorbing\": false},"
    print "  \"detectors\": ["
    for (d = 0; d < n; d++) {
        i = d % side; j = int(d / side)
        printf "    {\"name\": \"g%d_%d\", \"position\": [%.17g, %.17g, 0], \"normal\": [0, 0, 1]}%s\n",
               i, j, (i + 0.5) / side, (j + 0.5) / side, d + 1 < n ? "," : ""
    }
    print "  ],"
    print "  \"estimator\": {\"image_order\": 3, \"roulette_threshold\": 0.001, \"max_events\": 100000}"
    print "}"
}'
