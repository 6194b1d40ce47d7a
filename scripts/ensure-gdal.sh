#!/usr/bin/env bash
# Makes sure GDAL's command-line tools (gdalinfo) are present: the terrain
# tests read the flood rasters back with `gdalinfo -json`. As root on Debian
# installs `gdal-bin` (apt-get update once first if the package is unknown).
# Safe to run repeatedly.
set -eu
if command -v gdalinfo >/dev/null 2>&1; then exit 0; fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
  echo "== installing GDAL's tools (gdal-bin)"
  if ! apt-cache show gdal-bin >/dev/null 2>&1; then
    apt-get update -qq </dev/null >/dev/null || true
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gdal-bin </dev/null >/dev/null
else
  echo "gdalinfo not found: run 'sudo apt-get install gdal-bin' (the terrain tests skip their GDAL check without it)" >&2
  exit 1
fi
