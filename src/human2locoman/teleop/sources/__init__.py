"""XR sources: Vision Pro, Vuer/Open-TeleVision, recorded streams, scripted operators."""
