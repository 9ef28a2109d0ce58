#!/bin/sh
# Portability compile check of the OpenCL kernel (CTest kernel_portability),
# without a GPU: the complete source the engine would build (`polmc
# kernel-source`) for the built-in scene (9 detectors) and for a 4096-detector
# 64 x 64 floor grid (tests/lib/grid_scene.sh), specialised and generic, float
# and double, compiled by clang (Debian's clang 14) for NVIDIA
# (nvptx64-nvidia-nvcl, through the NVPTX back end to PTX) and AMD
# (amdgcn-amd-amdhsa, gfx900, front end and IR optimiser: -emit-llvm).
#
#   tests/engine/portability.sh POLMC [SOURCE_DIR]
#
# POLMC: the polmc binary; SOURCE_DIR: the repository (default: this
# script's parent).  Environment: CLANG (default clang-14, else clang);
# PORTABILITY_CONSTANT_LIMIT (default 65536: NVIDIA's constant bank, also
# OpenCL's minimum CL_DEVICE_MAX_CONSTANT_BUFFER_SIZE); PORTABILITY_AMDGCN_BACKEND=1
# also runs the AMDGPU back end (-S; slow, ~12 s per source, and LLVM 14's
# register allocator fails on some of these kernels, see README);
# PORTABILITY_XFAIL_CONSTANT=1 reports the constant-size assertions without
# failing on them; PORTABILITY_KEEP=DIR keeps the sources and PTX in DIR.
#
# Assertions, each printed as "ok"/"FAIL <name>":
#   source[...]   polmc kernel-source succeeds
#   nvptx[...]    clang compiles it to PTX without an error
#   amdgcn[...]   clang compiles it to LLVM IR for gfx900 without an error
#   complex[...]  metals (METHOD §3.2): the preprocessed specialised source of
#                 a scene whose faces all have k = 0 contains no complex
#                 Fresnel code (fresnel_metal), that of a metal scene does
#   constant-limit[...]  the program-scope __constant data of the source
#                 (every "__constant T NAME[N]" / "__constant T NAME" at the
#                 start of a line: the generated prelude's tables and any in
#                 the kernel) is at most the limit, and so is the PTX's .const
#                 data.  (The detector table is a kernel argument, in
#                 __constant memory only when it fits the device's limit, so
#                 the program-scope data stays small at 4096 detectors; a
#                 table written back into the source would fail here.)
# Float sources are compiled without cl_khr_fp64 (a float-only device must
# build them); double sources with it.  Clang does not define
# __OPENCL_VERSION__ (a device compiler's macro, which Random123 needs to
# pick its OpenCL features), so it is passed as -D__OPENCL_VERSION__=120.
# Exit: 0 all passed; 1 some assertion failed; 77 (skip) no clang, or clang
# lacks a target (after running the checks it can run).
set -eu
polmc=${1:?usage: portability.sh POLMC [SOURCE_DIR]}
src=${2:-$(cd "$(dirname "$0")/.." && pwd)}
limit=${PORTABILITY_CONSTANT_LIMIT:-65536}

clang=${CLANG:-}
if [ -z "$clang" ]; then
    for c in clang-14 clang; do
        if command -v "$c" > /dev/null 2>&1; then clang=$c; break; fi
    done
fi
if [ -z "$clang" ] || ! command -v "$clang" > /dev/null 2>&1; then
    echo "SKIP: no clang (Debian: apt-get install clang-14)"
    exit 77
fi
echo "compiler: $("$clang" --version | head -1)"
targets=$("$clang" -print-targets 2>/dev/null || true)
have() { printf '%s\n' "$targets" | grep -q "^ *$1 "; }
missing=
have nvptx64 || missing="$missing nvptx64"
have amdgcn || missing="$missing amdgcn"

if [ -n "${PORTABILITY_KEEP:-}" ]; then
    work=$PORTABILITY_KEEP
    mkdir -p "$work"
else
    work=$(mktemp -d "${TMPDIR:-/tmp}/polmc-port.XXXXXX")
    trap 'rm -rf "$work"' EXIT INT TERM
fi

fails=0
failed_names=
xfails=0
# pass NAME / flunk NAME [LOGFILE] [xfail]
pass() { echo "ok   $1"; }
flunk() {
    if [ "${3:-}" = xfail ]; then
        echo "XFAIL $1 (PORTABILITY_XFAIL_CONSTANT=1)"
        xfails=$((xfails + 1))
    else
        echo "FAIL $1"
        fails=$((fails + 1))
        failed_names="$failed_names
  $1"
    fi
    # the log: its errors when it has any (clang's warnings come first), else its start
    if [ -n "${2:-}" ] && [ -s "$2" ]; then
        if grep -q 'error' "$2"; then
            grep -A2 'error' "$2" | sed -n '1,25s/^/    /p'
        else
            sed -n '1,25s/^/    /p' "$2"
        fi
    fi
}

common="-x cl -cl-std=CL1.2 -D__OPENCL_VERSION__=120 -Xclang -finclude-default-header"
ext_base="+cl_khr_int64_base_atomics,+cl_khr_global_int32_base_atomics,+cl_khr_global_int32_extended_atomics,+cl_khr_local_int32_base_atomics,+cl_khr_local_int32_extended_atomics,+cl_khr_byte_addressable_store"

# constant_bytes FILE REALSIZE: bytes of program-scope __constant data
# declared at the start of a line (column 0: a kernel parameter list's
# "__constant real *P" is indented); "?" and the line on stderr for a type it
# does not know
constant_bytes() {
    awk -v realsize="$2" '
    function tsize(t,   base, n) {
        base = t; n = 1
        if (match(t, /[0-9]+$/)) { n = substr(t, RSTART) + 0; base = substr(t, 1, RSTART - 1) }
        if (n == 3) n = 4
        if (base ~ /^(char|uchar|bool)$/) return n
        if (base ~ /^(short|ushort|half)$/) return 2 * n
        if (base ~ /^(int|uint|float)$/) return 4 * n
        if (base ~ /^(long|ulong|double|size_t|ptrdiff_t|intptr_t|uintptr_t)$/) return 8 * n
        if (base == "real") return realsize * n
        return -1
    }
    /^(static[ \t]+)?(__constant|constant)[ \t]/ {
        line = $0
        sub(/=.*/, "", line)
        gsub(/\[/, " [ ", line); gsub(/\]/, " ] ", line); gsub(/;/, " ", line)
        k = split(line, w, /[ \t]+/)
        i = 1
        while (i <= k && (w[i] == "" || w[i] == "static" || w[i] == "__constant" || w[i] == "constant" || w[i] == "const" || w[i] == "unsigned")) i++
        if (i > k) next
        t = w[i]
        s = tsize(t)
        if (s < 0) { print "?"; print "constant_bytes: unknown type in: " $0 > "/dev/stderr"; bad = 1; exit }
        n = 1
        for (j = i + 1; j <= k; j++) if (w[j] == "[" && w[j + 1] ~ /^[0-9]+$/) n *= w[j + 1]
        total += s * n
        printf "%s %d B\n", t, s * n > "/dev/stderr"
    }
    END { if (!bad) print total + 0 }' "$1"
}

# ptx_const_bytes FILE: bytes of .const data in PTX
ptx_const_bytes() {
    awk '
    /^[ \t]*(\.visible[ \t]+|\.global[ \t]+|\.extern[ \t]+)*\.const[ \t]/ {
        s = 0
        if ($0 ~ /\.(b8|u8|s8)[ \t]/) s = 1
        else if ($0 ~ /\.(b16|u16|s16|f16)[ \t]/) s = 2
        else if ($0 ~ /\.(b32|u32|s32|f32)[ \t]/) s = 4
        else if ($0 ~ /\.(b64|u64|s64|f64)[ \t]/) s = 8
        n = 1
        line = $0
        while (match(line, /\[[0-9]+\]/)) { n *= substr(line, RSTART + 1, RLENGTH - 2); line = substr(line, RSTART + RLENGTH) }
        total += s * n
    }
    END { print total + 0 }' "$1"
}

grid=$work/grid4096.json
"$src/tests/lib/grid_scene.sh" 4096 > "$grid"

seen=
# builtin and grid4096 in every kind and precision; then the feature
# variants the host generates besides (specialised, float): a room without
# specular faces as a CPU device builds it (the walk with histories as
# lanes: fused for 9 detectors, the trace pass for 4096), the near-wall
# remedy, the black source disk with the deterministic series; metals
# (specialised, float and double): aluminium everywhere (one material) and
# aluminium and silver beside glass (per-face materials)
metalmix='materials={"glass": {"diffuse_reflectance": 0.5, "specular_fraction": 0.6, "ior": 1.5},
 "al": {"diffuse_reflectance": 0.5, "specular_fraction": 1, "ior": [0.96, 6.69]},
 "ag": {"diffuse_reflectance": 0.5, "specular_fraction": 0.6, "ior": [0.12, 3.3],
        "specular_model": "fresnel-normalized", "specular_reflectance": 0.5}}'
for scene in builtin grid4096 a0cpu a0cpugrid near black metal metalmix; do
    for kind in specialised generic; do
        for prec in float double; do
            case $scene in
                builtin|grid4096) ;;
                metal|metalmix) [ "$kind" = specialised ] || continue ;;
                *) [ "$kind$prec" = specialisedfloat ] || continue ;;
            esac
            tag=$scene-$kind-$prec
            label="$scene,$kind,$prec"
            set --
            [ "$scene" = grid4096 ] && set -- "$grid"
            [ "$scene" = a0cpu ] && set -- --set materials.paper.specular_fraction=0 --device-type cpu
            [ "$scene" = a0cpugrid ] && set -- "$grid" --set materials.paper.specular_fraction=0 --device-type cpu
            [ "$scene" = near ] && set -- --set estimator.near_wall_radius=0.15
            [ "$scene" = black ] && set -- --set source.absorbing=true --set estimator.image_series='"deterministic"'
            [ "$scene" = metal ] && set -- --set 'materials.paper.ior=[0.96, 6.69]'
            [ "$scene" = metalmix ] && set -- --set "$metalmix" \
                --set 'faces={"all": "glass", "floor": "al", "wall_x0": "ag", "ceiling": "al"}'
            [ "$kind" = generic ] && set -- "$@" --generic
            set -- "$@" --precision "$prec" --constant-limit "$limit"
            cl=$work/$tag.cl
            if "$polmc" kernel-source "$@" > "$cl" 2> "$work/$tag.gen.log"; then
                pass "source[$label]: polmc kernel-source ($(wc -c < "$cl" | tr -d ' ') bytes)"
            else
                flunk "source[$label]: polmc kernel-source $*" "$work/$tag.gen.log"
                continue
            fi
            # the same source as an earlier configuration: its results stand
            dup=
            for t in $seen; do
                if cmp -s "$cl" "$work/$t.cl"; then dup=$t; break; fi
            done
            if [ -n "$dup" ]; then
                echo "     $label: the same source as $dup (checked above)"
                continue
            fi
            seen="$seen $tag"
            ext=$ext_base
            [ "$prec" = double ] && ext="$ext,+cl_khr_fp64"
            # the complex Fresnel code only where a face is a metal
            case $kind,$scene in specialised,builtin|specialised,metal|specialised,metalmix) cplx=1 ;; *) cplx=0 ;; esac
            if [ "$cplx" = 1 ] && have nvptx64; then
                want=0
                [ "$scene" = builtin ] || want=1
                # shellcheck disable=SC2086
                if "$clang" $common -Xclang "-cl-ext=-all,$ext" -target nvptx64-nvidia-nvcl -E -P \
                        -o "$work/$tag.i" "$cl" > "$work/$tag.pp.log" 2>&1; then
                    got=0
                    grep -q 'fresnel_metal' "$work/$tag.i" && got=1
                    if [ "$got" = "$want" ]; then
                        pass "complex[$label]: complex Fresnel code $([ "$want" = 1 ] && echo compiled in || echo absent)"
                    else
                        flunk "complex[$label]: complex Fresnel code $([ "$got" = 1 ] && echo present || echo absent), expected the opposite"
                    fi
                else
                    flunk "complex[$label]: preprocessing" "$work/$tag.pp.log"
                fi
            fi
            # shellcheck disable=SC2086
            if have nvptx64; then
                if "$clang" $common -Xclang "-cl-ext=-all,$ext" -target nvptx64-nvidia-nvcl -S \
                        -o "$work/$tag.ptx" "$cl" > "$work/$tag.nv.log" 2>&1; then
                    nw=$(grep -c 'warning:' "$work/$tag.nv.log" || true)
                    pass "nvptx[$label]: PTX $(wc -l < "$work/$tag.ptx" | tr -d ' ') lines, $nw warnings"
                else
                    flunk "nvptx[$label]" "$work/$tag.nv.log"
                fi
            fi
            if have amdgcn; then
                # shellcheck disable=SC2086
                if "$clang" $common -Xclang "-cl-ext=-all,$ext" -target amdgcn-amd-amdhsa -mcpu=gfx900 \
                        -nogpulib -c -emit-llvm -o /dev/null "$cl" > "$work/$tag.amd.log" 2>&1; then
                    pass "amdgcn[$label]: LLVM IR for gfx900"
                else
                    flunk "amdgcn[$label]" "$work/$tag.amd.log"
                fi
                if [ "${PORTABILITY_AMDGCN_BACKEND:-0}" = 1 ]; then
                    # shellcheck disable=SC2086
                    if "$clang" $common -Xclang "-cl-ext=-all,$ext" -target amdgcn-amd-amdhsa \
                            -mcpu=gfx900 -nogpulib -S -o "$work/$tag.s" "$cl" > "$work/$tag.amds.log" 2>&1; then
                        pass "amdgcn-backend[$label]: gfx900 assembly"
                    else
                        flunk "amdgcn-backend[$label]" "$work/$tag.amds.log"
                    fi
                fi
            fi
            # the constant-size assertions (see the header)
            xf=
            [ "${PORTABILITY_XFAIL_CONSTANT:-0}" = 1 ] && xf=xfail
            rs=4
            [ "$prec" = double ] && rs=8
            bytes=$(constant_bytes "$cl" $rs 2> "$work/$tag.const.log")
            if [ "$bytes" = "?" ]; then
                flunk "constant-limit[$label]: cannot size the __constant data" "$work/$tag.const.log"
            elif [ "$bytes" -le "$limit" ]; then
                pass "constant-limit[$label]: program-scope __constant data $bytes B <= $limit B"
            else
                flunk "constant-limit[$label]: program-scope __constant data $bytes B > $limit B" \
                    "$work/$tag.const.log" $xf
            fi
            if [ -s "$work/$tag.ptx" ]; then
                pbytes=$(ptx_const_bytes "$work/$tag.ptx")
                if [ "$pbytes" -le "$limit" ]; then
                    pass "constant-limit[$label,ptx]: .const data $pbytes B <= $limit B"
                else
                    grep -E '^[[:space:]]*(\.visible[[:space:]]+)?\.const[[:space:]]' "$work/$tag.ptx" |
                        cut -c1-70 > "$work/$tag.ptxc.log"
                    flunk "constant-limit[$label,ptx]: .const data $pbytes B > $limit B" \
                        "$work/$tag.ptxc.log" $xf
                fi
            fi
        done
    done
done

echo "portability: $fails failed assertion(s), $xfails xfail(s)"
if [ "$fails" -gt 0 ]; then
    echo "failed:$failed_names"
    exit 1
fi
if [ -n "$missing" ]; then
    echo "SKIP: $clang lacks the target(s):$missing"
    exit 77
fi
exit 0
