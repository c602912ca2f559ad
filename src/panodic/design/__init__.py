"""panodic.design"""
