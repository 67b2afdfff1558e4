"""The observer: the robot as tf now; stop conditions and the grip check later."""
