"""Inputs: units and their conversion at the edge, the mission mini-language, its dataclasses and loader."""
