# mamm CLI
