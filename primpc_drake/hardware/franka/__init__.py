"""The Franka Panda: the arm backend interface, the franky backend, the adapter and its
LCM driver process. No Drake."""
