# SPDX-License-Identifier: GPL-3.0-or-later
# udev/: device access rules for the counter card.
set(RLGC_UDEV_RULES_DIR "/etc/udev/rules.d" CACHE PATH "Where cmake --install puts the udev rules")
install(FILES 70-rlgc-counter-card.rules DESTINATION ${RLGC_UDEV_RULES_DIR})
