"""Motion capture: NatNet and pose-over-UDP packets, the pose source and its LCM driver
process. No Drake."""
