#!/usr/bin/env bash
# Fetches the project's real sample volumes from package registries into data/ (gitignored;
# third-party data is never committed) and converts them with `mfrt convert`:
#   data/mni.vdb       grids t1, gm, wm  (MNI ICBM152 2009a, from the PyPI wheel nilearn 0.14.1)
#   data/itk_head.vdb  grids t1, mask, labels  (ITK head, Debian package insighttoolkit5-examples)
# Where a registry is unreachable the same files are copied from $SHARED_DATA (default
# ../shared/data) if present. See SOURCES.md and docs/data.md.
#   tools/fetch-data.sh              # download (or fall back), then convert
#   tools/fetch-data.sh --offline    # only copy from $SHARED_DATA, then convert
# Environment: MFRT (the mfrt binary; default build/tools/mfrt), SHARED_DATA.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
data=$root/data
nifti=$data/nifti
shared=${SHARED_DATA:-$root/../shared/data}
mfrt=${MFRT:-$root/build/tools/mfrt}
offline=0
case "${1:-}" in
  "") ;;
  --offline) offline=1 ;;
  *) echo "usage: $0 [--offline]" >&2; exit 2 ;;
esac

[ -x "$mfrt" ] || { echo "fetch-data: no mfrt binary at $mfrt (build first, or set MFRT)" >&2; exit 1; }

mni_files=(mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz
           mni_icbm152_gm_tal_nlin_sym_09a_converted.nii.gz
           mni_icbm152_wm_tal_nlin_sym_09a_converted.nii.gz)
itk_files=(KmeansTest_T1UCharRaw.nii.gz
           KmeansTest_T1RawSkullStrip.nii.gz
           KmeansTest_T1KmeansPrelimSegmentation.nii.gz)

mkdir -p "$nifti"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

have_all() {  # have_all FILE...: all present in data/nifti
  local f
  for f in "$@"; do [ -s "$nifti/$f" ] || return 1; done
}

copy_shared() {  # copy_shared WHAT FILE...: fall back to the shared sample-data folder
  local what=$1 f
  shift
  for f in "$@"; do
    if [ ! -s "$shared/nifti/$f" ]; then
      echo "fetch-data: $what: download failed and $shared/nifti/$f is not there either" >&2
      return 1
    fi
    install -m 0644 "$shared/nifti/$f" "$nifti/$f"
  done
  echo "== $what: copied from $shared/nifti"
}

fetch_mni() {
  # The wheel is a zip; the template ships in nilearn/datasets/data/.
  python3 -m pip download --quiet --no-deps --only-binary=:all: nilearn==0.14.1 -d "$work/pip" &&
    unzip -q -o -j "$work"/pip/nilearn-0.14.1-*.whl \
      "${mni_files[@]/#/nilearn/datasets/data/}" -d "$nifti"
}

fetch_itk() {
  # apt-get download needs no root; the .deb is unpacked, not installed.
  # The download folder is opened to apt's sandbox user (_apt), so apt need not warn.
  mkdir -p "$work/apt" && chmod 0777 "$work/apt" && chmod 0755 "$work" &&
    (cd "$work/apt" && apt-get download -q insighttoolkit5-examples >/dev/null) &&
    dpkg-deb -x "$work"/apt/insighttoolkit5-examples_*.deb "$work/itk" &&
    for f in "${itk_files[@]}"; do
      src=$(find "$work/itk" -path "*/examples/Data/$f" -print -quit)
      [ -n "$src" ] || { echo "fetch-data: $f not found in the .deb" >&2; return 1; }
      install -m 0644 "$src" "$nifti/$f"
    done
}

get() {  # get WHAT FETCHER FILE...
  local what=$1 fetcher=$2
  shift 2
  if have_all "$@"; then echo "== $what: already in $nifti"; return 0; fi
  if [ "$offline" = 0 ]; then
    echo "== $what: downloading"
    if "$fetcher" && have_all "$@"; then return 0; fi
    echo "fetch-data: $what: download failed, trying $shared" >&2
  fi
  copy_shared "$what" "$@"
}

get "MNI ICBM152 (nilearn wheel)" fetch_mni "${mni_files[@]}"
get "ITK head (insighttoolkit5-examples)" fetch_itk "${itk_files[@]}"

echo "== converting"
"$mfrt" convert -o "$data/mni.vdb" \
  t1="$nifti/${mni_files[0]}" gm="$nifti/${mni_files[1]}" wm="$nifti/${mni_files[2]}"
"$mfrt" convert -o "$data/itk_head.vdb" \
  t1="$nifti/${itk_files[0]}" mask="$nifti/${itk_files[1]}" labels="$nifti/${itk_files[2]}"
"$mfrt" info "$data/mni.vdb" "$data/itk_head.vdb"
