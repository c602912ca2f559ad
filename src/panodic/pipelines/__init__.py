"""panodic.pipelines"""
