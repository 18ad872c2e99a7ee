"""What the driver processes talk over: CAN buses, LCM over UDP multicast, address
checks, clocks and the process group that starts and stops them. No Drake."""
