#!/bin/bash
# Installs the build tree into a temporary prefix and runs the installed program from another
# directory: --help, a simulation, the man pages (recoil(1) and one per command), the bash
# completion, the example configurations and the documentation.
set -euo pipefail
build=$1
prefix=$(mktemp -d)
work=$(mktemp -d)
trap 'rm -rf "$prefix" "$work"' EXIT
fail() { echo "install test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >/dev/null
cd "$work"  # nowhere near the source or build tree
"$prefix"/bin/recoil --help >help.txt || fail "recoil --help failed"
grep -q simulate help.txt || fail "recoil --help does not list simulate"

# The man pages: one for the program, one per command listed by --help.
for cmd in $(sed -n '/^Subcommands:/,$p' help.txt | awk 'NR > 1 && NF {print $1}'); do
  page="$prefix/share/man/man1/recoil-$cmd.1"
  [[ -f $page ]] || fail "no man page for '$cmd' ($page)"
  MANWIDTH=100 man -l "$page" 2>/dev/null | grep -q "recoil $cmd" || fail "man -l $page does not render"
done
MANWIDTH=100 man -l "$prefix/share/man/man1/recoil.1" >man.txt 2>man.err || fail "man -l recoil.1: $(cat man.err)"
grep -q "EXIT STATUS" man.txt || fail "recoil(1) has no EXIT STATUS section"
if grep -q "warning" man.err; then fail "groff warnings: $(cat man.err)"; fi

# Bash completion: valid bash, completes commands and --set keys.
comp="$prefix/share/bash-completion/completions/recoil"
bash -n "$comp" || fail "completion script is not valid bash"
got=$(bash -c 'source "$1"; COMP_WORDS=(recoil si); COMP_CWORD=1; _recoil; echo "${COMPREPLY[*]}"' _ "$comp")
[[ $got == simulate ]] || fail "completion of 'recoil si' gave '$got'"
got=$(bash -c 'source "$1"; COMP_WORDS=(recoil simulate --set spring.); COMP_CWORD=3; _recoil; echo "${COMPREPLY[*]}"' _ "$comp")
[[ $got == *spring.k=* && $got == *spring.F_0=* ]] || fail "completion of '--set spring.' gave '$got'"

# The installed program runs an installed example from here, and its outputs land here.
ex="$prefix/share/recoil/examples"
[[ -f $ex/p64.toml && -f $ex/paper.toml && -f $ex/spring_sweep.py ]] || fail "examples missing in $ex"
"$prefix"/bin/recoil simulate "$ex/paper.toml" --dt-out 1e-3 --summary summary.json >series.csv
head -1 series.csv | grep -q '^t,phi,x_r' || fail "simulate wrote no time series"
grep -q '"phi_max"' summary.json || fail "simulate wrote no summary"
"$prefix"/bin/recoil simulate --set pistol.m_s=-1 2>err.txt && fail "a bad value was accepted"
grep -q "pistol.m_s: must be > 0" err.txt || fail "unexpected error text: $(cat err.txt)"

for page in README.md model.md parameters.md configuration.md effects.md interface.md outputs-summary.md; do
  [[ -f $prefix/share/doc/recoil/$page ]] || fail "docs/$page not installed"
done
echo "install test: ok ($prefix)"
