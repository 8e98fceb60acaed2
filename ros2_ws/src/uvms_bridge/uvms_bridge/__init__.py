"""Bridge between the UVMS suite's joint-space references and real vehicle and arm controllers."""
