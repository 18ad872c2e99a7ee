"""The Allegro Hand v4: CAN protocol, limits, PD, the driver (its thread-safe core and
the LCM process around it), watchdogs, the emulated hand and the fault table. No Drake."""
