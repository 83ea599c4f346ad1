#!/usr/bin/env bash
# The shared libraries export only medspring's own symbols: libmedspring.so its C++ ones
# (namespace medspring, with its types' vtables and typeinfo), libmedspring_c.so the C calls
# of medspring.h; nothing of ITK, CHOLMOD, METIS, TetGen, Bullet or OpenGL.
# Usage: check_exports.sh LIBMEDSPRING LIBMEDSPRING_C
set -euo pipefail
status=0
cxx=$(nm -D --defined-only -C "$1" | cut -d' ' -f3-)
c=$(nm -D --defined-only "$2" | awk '{print $3}')
[ -n "$cxx" ] && [ -n "$c" ] || { echo "no exported symbols found in $1 or $2" >&2; exit 1; }
# A function template's instance is named with its return type first (e.g. "bool medspring::...").
foreign=$(grep -v -E '^((vtable|typeinfo|typeinfo name|VTT|non-virtual thunk to|construction vtable for) (for )?)?([A-Za-z_][A-Za-z0-9_:]* )?[^ ]*medspring::' <<<"$cxx" || true)
if [ -n "$foreign" ]; then
  echo "$1 exports symbols that are not medspring's:" >&2
  head -20 <<<"$foreign" >&2
  status=1
fi
for bad in 'itk::' 'cholmod' 'METIS' 'tetgen' 'btSoft' 'glfw' 'eglGet' 'glDraw'; do
  if grep -i -q -- "^[^(]*$bad" <<<"$cxx"; then
    echo "$1 exports a symbol of $bad" >&2
    status=1
  fi
done
if grep -v -q '^medspring_' <<<"$c"; then
  echo "$2 exports symbols beyond the C API:" >&2
  grep -v '^medspring_' <<<"$c" | head -20 >&2
  status=1
fi
echo "exports: $(wc -l <<<"$cxx") C++ symbols of medspring, $(wc -l <<<"$c") C calls"
exit $status
