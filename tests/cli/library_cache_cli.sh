#!/usr/bin/env bash
# mamm align --cache (docs/libraries.md): a folder's features cached in FOLDER/.mamm-cache by
# default, the output BVH byte-identical with the cache off, written and read; a changed file and a
# changed option rebuild it; a truncated cache warns once, naming it, and gives the same output; a
# place where no cache can be written warns and aligns; --cache FILE for repeated --motion files;
# --cache naming --out is refused.
# usage: library_cache_cli.sh MAMM REPO_DIR WORK_DIR
set -u
MAMM=$1
REPO=$2
W=$3
rm -rf "$W" && mkdir -p "$W/lib"
cp "$REPO/data/cmu_01_01_30fps.bvh" "$REPO/data/cmu_01_03_30fps_12s.bvh" "$W/lib/"
CONTROL=$REPO/data/wave_chirp.json
CACHE=$W/lib/.mamm-cache/library.mammcache
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
# align NAME [ARGS...]: the library aligned to the chirp (a short schedule) into W/NAME.bvh,
# stderr in W/NAME.err; returns mamm's exit status.
align() {
  local name=$1
  shift
  "$MAMM" align --motion "$W/lib" --control "$CONTROL" --out "$W/$name.bvh" --stages 2 --rounds 2 "$@" \
    >/dev/null 2>"$W/$name.err"
}
has() { grep -qF -- "$2" "$W/$1.err" || fail "$1: stderr lacks '$2': $(cat "$W/$1.err")"; }
warnings() { grep -c "warning" "$W/$1.err"; }

# 1. --cache off writes no cache; the default (auto) writes one, the next run reads it; all three
#    outputs are the same bytes.
align off --cache off || fail "off: $(cat "$W/off.err")"
[ -e "$W/lib/.mamm-cache" ] && fail "--cache off made $W/lib/.mamm-cache"
align first || fail "first: $(cat "$W/first.err")"
has first "mamm align: wrote the library's features to the cache $CACHE"
[ -s "$CACHE" ] || fail "no cache at $CACHE"
align second || fail "second: $(cat "$W/second.err")"
has second "mamm align: read the library's features from the cache $CACHE"
cmp -s "$W/off.bvh" "$W/first.bvh" || fail "the output with a new cache differs from --cache off"
cmp -s "$W/off.bvh" "$W/second.bvh" || fail "the output from the cache differs from --cache off"

# 2. An option that shapes preparation rebuilds; back to the first, rebuilds again.
align fps24 --fps 24 || fail "fps24: $(cat "$W/fps24.err")"
has fps24 "mamm align: rebuilt the library cache (it was prepared with other options or another mamm version): $CACHE"
align fps24_again --fps 24 || fail "fps24_again: $(cat "$W/fps24_again.err")"
has fps24_again "read the library's features from the cache"
cmp -s "$W/fps24.bvh" "$W/fps24_again.bvh" || fail "the 24 fps outputs differ"
"$MAMM" align --motion "$W/lib" --control "$CONTROL" --out "$W/fps24_off.bvh" --stages 2 --rounds 2 --fps 24 \
  --cache off >/dev/null 2>&1
cmp -s "$W/fps24.bvh" "$W/fps24_off.bvh" || fail "the 24 fps output differs from --cache off"

# 3. A file touched with new content rebuilds, and the output is the fresh one.
align before_touch || fail "before_touch: $(cat "$W/before_touch.err")"
sed -i '$ s/\([0-9]\)\([^0-9]*\)$/\1 \2/' "$W/lib/cmu_01_03_30fps_12s.bvh"  # a space in the last line
align touched || fail "touched: $(cat "$W/touched.err")"
has touched "mamm align: rebuilt the library cache ($W/lib/cmu_01_03_30fps_12s.bvh changed): $CACHE"

# 4. A truncated cache: one warning naming it, rebuilt, the same output as --cache off.
head -c 1000 "$CACHE" >"$W/short" && mv "$W/short" "$CACHE"
align truncated || fail "truncated: $(cat "$W/truncated.err")"
has truncated "mamm align: warning: $CACHE: not a usable library cache: truncated or extended: the header gives"
has truncated "; rebuilding it"
[ "$(warnings truncated)" = 1 ] || fail "truncated: $(warnings truncated) warnings"
align touched_off --cache off
cmp -s "$W/truncated.bvh" "$W/touched_off.bvh" || fail "the output after a truncated cache differs"
align after_truncated
has after_truncated "read the library's features from the cache"

# 5. No cache can be written (its folder's name taken by a file): a warning, the same output.
rm -rf "$W/lib/.mamm-cache" && echo "not a folder" >"$W/lib/.mamm-cache"
align unwritable || fail "unwritable: $(cat "$W/unwritable.err")"
has unwritable "mamm align: warning: cannot write the library cache: $CACHE: cannot create the folder $W/lib/.mamm-cache"
has unwritable "; aligning without it"
cmp -s "$W/unwritable.bvh" "$W/touched_off.bvh" || fail "the output without a writable cache differs"
rm -f "$W/lib/.mamm-cache"

# 6. --cache FILE for repeated --motion files.
lib_files=(--motion "$W/lib/cmu_01_01_30fps.bvh" --motion "$W/lib/cmu_01_03_30fps_12s.bvh")
"$MAMM" align "${lib_files[@]}" --control "$CONTROL" --out "$W/named1.bvh" --stages 2 --rounds 2 \
  --cache "$W/named.cache" >/dev/null 2>"$W/named1.err" || fail "named1: $(cat "$W/named1.err")"
has named1 "wrote the library's features to the cache $W/named.cache"
"$MAMM" align "${lib_files[@]}" --control "$CONTROL" --out "$W/named2.bvh" --stages 2 --rounds 2 \
  --cache "$W/named.cache" >/dev/null 2>"$W/named2.err" || fail "named2: $(cat "$W/named2.err")"
has named2 "read the library's features from the cache $W/named.cache"
cmp -s "$W/named1.bvh" "$W/touched_off.bvh" || fail "the --cache FILE output differs"
cmp -s "$W/named2.bvh" "$W/touched_off.bvh" || fail "the output from --cache FILE differs"
"$MAMM" align "${lib_files[@]}" --control "$CONTROL" --out "$W/x.bvh" >/dev/null 2>"$W/files_auto.err"
[ -e "$W/lib/.mamm-cache" ] && fail "auto cached repeated --motion files"

# 7. --cache naming --out: a usage error, nothing written.
"$MAMM" align --motion "$W/lib" --control "$CONTROL" --out "$W/same.bvh" --cache "$W/same.bvh" >/dev/null 2>"$W/same.err"
rc=$?
[ $rc = 2 ] || fail "--cache = --out: exit $rc"
has same "mamm align: --cache and --out name the same file"
[ -e "$W/same.bvh" ] && fail "--cache = --out wrote $W/same.bvh"

[ $fails = 0 ] && echo "library cache CLI: all checks passed"
exit $((fails > 0))
