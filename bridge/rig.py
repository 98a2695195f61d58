"""The rig's dimensions and delays: one default each, for the bridge and the simulators alike.

These describe the platform and the helicopter, not deckhand: on a real rig they are measured
(docs/guidance.md, "Measuring the rig") and given in ``[mission]`` or on the command line. The
simulated platform and helicopter are built with these same values, so the bridge's defaults
fly the project's own simulators without an option (before, the bridge assumed the antenna
1 m above the deck and a 2 m hook while the simulators had 0.6 m and 1 m, and the hook went
0.39 m below the handle).
"""

from __future__ import annotations

from typing import Final

#: The platform's GPS antenna (its phase centre) above the deck the buckets stand on.
ANTENNA_ABOVE_DECK_M: Final = 0.6
#: The deck above the ground (the simulated platform's; the bridge reads the deck from STATUS).
DECK_ABOVE_GROUND_M: Final = 1.0
#: The hook below the helicopter's reference point (the point its altitude is of).
HOOK_LENGTH_M: Final = 1.0
#: The platform's delay from a GPS fix to the first byte of the TARGETS frame that carries it.
FIX_LATENCY_S: Final = 0.05
#: The platform radio's baud rate (for the frame's own transmission time).
PLATFORM_BAUD: Final = 57_600
