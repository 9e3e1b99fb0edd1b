# tests for motion
