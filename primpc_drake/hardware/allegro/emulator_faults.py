"""The fault kinds the emulated hand can inject (``--fault KIND@TIME``), without MuJoCo,
so a command line can list them cheaply; ``AllegroHandEmulator.inject`` implements them."""

FAULT_KINDS = {
    "drop_positions": "drop every position frame of the index finger from now on",
    "silence": "send nothing at all (no positions, no answers) from now on",
    "high_temperature": "report the HIGH_TEMPERATURE fault bit in HAND_INFO answers",
    "internal_communication": "report the INTERNAL_COMMUNICATION fault bit in HAND_INFO answers",
    "freeze_encoders": "keep streaming position frames with the values stuck",
    "bus_error": "put an error frame on the bus",
    "bus_off": "the bus dies: nothing received or sent; the hand keeps its last torque",
    "garbage": "one frame each of wrong DLC, unknown id and extended id (counted, not a fault)",
}
FAULT_KIND_NAMES = list(FAULT_KINDS)
