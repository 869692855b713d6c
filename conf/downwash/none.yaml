# No rotor downwash on the payload (the default: today's runs).
enabled: false
