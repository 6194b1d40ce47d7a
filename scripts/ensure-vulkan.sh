#!/usr/bin/env bash
# Makes sure a Vulkan driver is present; on a machine without a GPU driver
# installs Mesa's software one (lavapipe). Safe to run repeatedly.
set -eu
has_icd() {
  ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json 2>/dev/null | grep -q . &&
    ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1'
}
if has_icd; then exit 0; fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
  echo "== installing Mesa's Vulkan driver (mesa-vulkan-drivers, libvulkan1)"
  apt-get update -qq </dev/null >/dev/null || true
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers libvulkan1 </dev/null >/dev/null
else
  echo "no Vulkan driver found: run 'sudo apt-get install mesa-vulkan-drivers libvulkan1' (or install your GPU's driver)" >&2
  exit 1
fi
