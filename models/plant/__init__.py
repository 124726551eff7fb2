"""The simulator: motion profiles and sensor models producing raw counts."""
