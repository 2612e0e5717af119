"""What a person looks at: report plots, and the machine-speed reference printed beside every timing."""
