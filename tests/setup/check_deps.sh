#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Fails, naming the package, when the build uses a file that scripts/setup-deps.sh would not
# put on a fresh machine: a header, a library, a CMake package file or a tool that comes
# from a Debian package not in setup-deps' list (nor pulled in by one in it), or from no
# package at all (installed by hand).
#   check_deps.sh BUILD_DIR SETUP_DEPS_SCRIPT
# What the build used is read off the build itself: the compilers' dependency files (every
# header each object included), each target's link line (every library), the CMake cache
# (every package configuration found) and the tools configured.
set -uo pipefail
build=$(cd "${1:?build dir}" && pwd)
setup=${2:?setup-deps.sh}
src=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# 1. The files: absolute paths outside the source and build trees.
{
  find "$build" -name '*.o.d' -print0 | xargs -0 -r cat | tr ' \\' '\n\n' | sed 's/:$//'
  find "$build" -path '*CMakeFiles/*.dir/link.txt' -print0 | xargs -0 -r cat | tr ' ' '\n' |
    while read -r tok; do
      case "$tok" in
        -l*) f=$("${CXX:-g++}" -print-file-name="lib${tok#-l}.so"); [ "$f" != "lib${tok#-l}.so" ] && echo "$f" ;;
        /*.so|/*.so.*|/*.a) echo "$tok" ;;
      esac
    done
  sed -n 's/^[A-Za-z0-9_]*_DIR:PATH=\(\/.*\)$/\1/p' "$build/CMakeCache.txt" | while read -r d; do ls "$d"/*onfig.cmake 2>/dev/null; done
  sed -n 's/^CMAKE_\(CXX_COMPILER\|MAKE_PROGRAM\|COMMAND\):[A-Z]*=\(\/.*\)$/\2/p; s/^PKG_CONFIG_EXECUTABLE:FILEPATH=\(\/.*\)$/\1/p' \
    "$build/CMakeCache.txt"
  command -v cmake
} | grep '^/' | xargs -d '\n' realpath -ms | grep -v -e "^$src/" -e "^$build/" | sort -u > "$tmp/used"
[ -s "$tmp/used" ] || { echo "check_deps: found no files the build used under $build (is it built?)"; exit 1; }

# 2. Who owns each file: dpkg's file lists, read once. Debian 12 merges /usr: a file
#    registered as /lib/… is used as /usr/lib/… (and the other way round), and a symlink
#    counts by its target too.
awk 'FNR == 1 { p = FILENAME; sub(/.*\//, "", p); sub(/\.list$/, "", p); sub(/:.*/, "", p) } { print $0 "\t" p }' \
  /var/lib/dpkg/info/*.list > "$tmp/owners"
xargs -d '\n' readlink -m < "$tmp/used" | paste "$tmp/used" - > "$tmp/resolved"
awk -F'\t' '
  NR == FNR { own[$1] = own[$1] " " $2; next }
  function owners(path,   o, alt) {
    o = own[path]
    if (path ~ /^\/usr\/(lib|bin|sbin)\//) { alt = substr(path, 5); o = o own[alt] }
    if (path ~ /^\/(lib|lib64|bin|sbin)\//) { o = o own["/usr" path] }
    return o
  }
  { print $1 "\t" owners($1) owners($2) }' "$tmp/owners" "$tmp/resolved" > "$tmp/owned"

# 3. What a fresh machine would have: the base system (essential and required packages),
#    setup-deps' packages, and everything they depend on, by name or through Provides.
dpkg-query -W -f='${Package}\t${Essential}\t${Priority}\t${Depends}, ${Pre-Depends}\t${Provides}\n' > "$tmp/db"
{ awk -F'\t' '$2 == "yes" || $3 == "required" { print $1 }' "$tmp/db"; bash "$setup" --list all; } | sort -u > "$tmp/wanted"
awk -F'\t' '
  NR == FNR { want[$1] = 1; next }
  { deps[$1] = $4; n = split($5, pr, ","); for (i = 1; i <= n; i++) { v = pr[i]; gsub(/ *\(.*\)| /, "", v); sub(/:.*/, "", v); if (v != "") provider[v] = provider[v] " " $1 } ; installed[$1] = 1 }
  END {
    for (p in want) queue[++tail] = p
    head = 1
    while (head <= tail) {
      p = queue[head++]
      if (p in have) continue
      have[p] = 1
      n = split(deps[p], alts, ",")
      for (i = 1; i <= n; i++) {
        m = split(alts[i], choice, "|")
        for (j = 1; j <= m; j++) {
          d = choice[j]; gsub(/ *\(.*\)| /, "", d); sub(/:.*/, "", d)
          if (d == "") continue
          if (d in installed) queue[++tail] = d
          k = split(provider[d], ps, " "); for (x = 1; x <= k; x++) queue[++tail] = ps[x]
        }
      }
    }
    for (p in have) print p
  }' "$tmp/wanted" "$tmp/db" | sort -u > "$tmp/closure"

# 4. Every used file must have an owner in the closure; one line per missing package.
awk -F'\t' -v setup="scripts/setup-deps.sh" '
  NR == FNR { ok[$1] = 1; next }
  {
    n = split($2, o, " "); good = 0; names = ""
    for (i = 1; i <= n; i++) { if (o[i] in ok) good = 1; if (index(" " names " ", " " o[i] " ") == 0) names = names (names ? " " : "") o[i] }
    files++
    if (good) { for (i = 1; i <= n; i++) if (o[i] in ok) used[o[i]] = 1; next }
    key = names == "" ? "(no package)" : names
    count[key]++; if (!(key in example)) example[key] = $1
  }
  END {
    bad = 0
    for (k in count) {
      bad = 1
      if (k == "(no package)") printf "check_deps: the build uses %d file(s) no Debian package installed (installed by hand?), e.g. %s\n", count[k], example[k]
      else printf "check_deps: the build uses %d file(s) of package %s, e.g. %s, which %s does not install: add %s to it\n", count[k], k, example[k], setup, k
    }
    if (!bad) { p = 0; for (k in used) p++; printf "check_deps: %d files the build used, from %d packages, all installed by setup-deps or the base system\n", files, p }
    exit bad
  }' "$tmp/closure" "$tmp/owned"
